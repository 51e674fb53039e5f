; The paper's example trace problem: i1 is not fragile, i2 and i3 are.
; The teacher's optimal plan opens a second box: 8 steps.
(define (problem packing-paper)
  (:domain packing)
  (:objects i1 i2 i3 - item b1 b2 - box)
  (:init (handempty) (on_shelf i1) (on_shelf i2) (on_shelf i3)
         (box_empty b1) (box_empty b2) (not_fragile i1))
  (:goal (and (item_packed i1) (item_packed i2) (item_packed i3))))
