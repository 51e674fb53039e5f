; The robot packing domain as the robot knows it: M~ = M* (domain.pddl) without the
; predicate not_fragile. The robot cannot tell fragile items from sturdy ones, so in
; this model anything may be dropped and anything may be stacked on.
(define (domain robot_packing)
  (:requirements :strips :typing :action-costs)
  (:types item box container)
  (:predicates
    (handempty)
    (loose ?i - item)
    (clear ?i - item)
    (in_container ?i - item ?c - container)
    (top_free ?i - item)
    (holding ?i - item)
    (held_from_top ?i - item)
    (box_open ?b - box)
    (box_empty ?b - box)
    (on_top ?i - item ?b - box)
    (item_packed ?i - item))
  (:functions (total-cost) - number)

  (:action open_box
    :parameters (?b - box)
    :precondition (and (handempty))
    :effect (and (box_open ?b) (increase (total-cost) 1)))

  (:action press_button
    :parameters (?c - container ?i - item)
    :precondition (and (handempty) (in_container ?i ?c))
    :effect (and (top_free ?i) (increase (total-cost) 1)))

  (:action horizontal_grasp
    :parameters (?i - item)
    :precondition (and (handempty) (loose ?i) (clear ?i))
    :effect (and (holding ?i) (not (loose ?i)) (not (handempty)) (increase (total-cost) 1)))

  (:action vertical_grasp
    :parameters (?i - item)
    :precondition (and (handempty) (loose ?i) (top_free ?i))
    :effect (and (holding ?i) (held_from_top ?i) (not (loose ?i)) (not (handempty))
                 (increase (total-cost) 2)))

  (:action drop
    :parameters (?i - item ?b - box)
    :precondition (and (holding ?i) (box_open ?b) (box_empty ?b))
    :effect (and (item_packed ?i) (handempty) (on_top ?i ?b)
                 (not (holding ?i)) (not (held_from_top ?i)) (not (box_empty ?b))
                 (increase (total-cost) 1)))

  (:action drop_on
    :parameters (?i - item ?j - item ?b - box)
    :precondition (and (holding ?i) (box_open ?b) (on_top ?j ?b))
    :effect (and (item_packed ?i) (handempty) (on_top ?i ?b)
                 (not (on_top ?j ?b)) (not (holding ?i)) (not (held_from_top ?i))
                 (increase (total-cost) 1)))

  (:action place
    :parameters (?i - item ?b - box)
    :precondition (and (holding ?i) (held_from_top ?i) (box_open ?b) (box_empty ?b))
    :effect (and (item_packed ?i) (handempty) (on_top ?i ?b)
                 (not (holding ?i)) (not (held_from_top ?i)) (not (box_empty ?b))
                 (increase (total-cost) 2)))

  (:action place_on
    :parameters (?i - item ?j - item ?b - box)
    :precondition (and (holding ?i) (held_from_top ?i) (box_open ?b) (on_top ?j ?b))
    :effect (and (item_packed ?i) (handempty) (on_top ?i ?b)
                 (not (on_top ?j ?b)) (not (holding ?i)) (not (held_from_top ?i))
                 (increase (total-cost) 2))))
