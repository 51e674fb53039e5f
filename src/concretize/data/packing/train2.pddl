; A second teaching problem: the cup is not fragile, the lamp and the clock are.
(define (problem packing-train2)
  (:domain packing)
  (:objects lamp cup clock - item crate1 crate2 - box)
  (:init (handempty) (on_shelf lamp) (on_shelf cup) (on_shelf clock)
         (box_empty crate1) (box_empty crate2) (not_fragile cup))
  (:goal (and (item_packed lamp) (item_packed cup) (item_packed clock))))
