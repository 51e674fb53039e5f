; The simulated robot packing domain of the paper (IV.B, Fig. 3): the complete model M*.
; The robot packs every item into a box. Fragility is (not_fragile ?i), true in the
; initial state of each item that is not fragile; it enters two constraints:
;   - a fragile item may not be dropped (drop and drop_on need it of the item ?i);
;   - a fragile item may not be stacked on (drop_on and place_on need it of ?j).
; horizontal_grasp needs clear surroundings and no button; vertical_grasp needs
; nothing above the item: an item inside a container is exposed by pressing the
; container's button first. A horizontally held item can only be dropped; place
; needs a vertical grasp. Items go into an empty box (drop, place) or onto the
; box's top item (drop_on, place_on). Vertical grasps and careful placing cost 2,
; everything else 1. The robot's model M~ (incomplete.pddl) lacks not_fragile.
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
    (item_packed ?i - item)
    (not_fragile ?i - item))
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
    :precondition (and (holding ?i) (box_open ?b) (box_empty ?b) (not_fragile ?i))
    :effect (and (item_packed ?i) (handempty) (on_top ?i ?b)
                 (not (holding ?i)) (not (held_from_top ?i)) (not (box_empty ?b))
                 (increase (total-cost) 1)))

  (:action drop_on
    :parameters (?i - item ?j - item ?b - box)
    :precondition (and (holding ?i) (box_open ?b) (on_top ?j ?b) (not_fragile ?i) (not_fragile ?j))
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
    :precondition (and (holding ?i) (held_from_top ?i) (box_open ?b) (on_top ?j ?b) (not_fragile ?j))
    :effect (and (item_packed ?i) (handempty) (on_top ?i ?b)
                 (not (on_top ?j ?b)) (not (holding ?i)) (not (held_from_top ?i))
                 (increase (total-cost) 2))))
