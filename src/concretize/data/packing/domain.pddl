; The packing domain of the paper (Fig. 1), complete model M*.
; A fragile item may not be stacked on: stack needs (not_fragile ?i2).
(define (domain packing)
  (:requirements :strips :typing)
  (:types item box)
  (:predicates
    (box_open ?b - box)
    (box_empty ?b - box)
    (on_shelf ?i - item)
    (handempty)
    (holding ?i - item)
    (item_packed ?i - item)
    (on_top ?i - item ?b - box)
    (not_fragile ?i - item))

  (:action open_box
    :parameters (?b - box)
    :precondition (and (handempty))
    :effect (and (box_open ?b)))

  (:action grasp
    :parameters (?i - item)
    :precondition (and (on_shelf ?i) (handempty))
    :effect (and (holding ?i) (not (on_shelf ?i)) (not (handempty))))

  (:action place
    :parameters (?i1 - item ?b - box)
    :precondition (and (holding ?i1) (box_open ?b) (box_empty ?b))
    :effect (and (item_packed ?i1) (handempty) (on_top ?i1 ?b)
                 (not (holding ?i1)) (not (box_empty ?b))))

  (:action stack
    :parameters (?i1 - item ?i2 - item ?b - box)
    :precondition (and (holding ?i1) (box_open ?b) (not_fragile ?i2) (on_top ?i2 ?b))
    :effect (and (item_packed ?i1) (handempty) (on_top ?i1 ?b)
                 (not (on_top ?i2 ?b)) (not (holding ?i1)))))
