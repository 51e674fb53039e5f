; The demo problem: the vase and the glass are fragile, the book is not.
; One box would need a fragile item under another, so the true optimum
; uses two boxes; a plan that ignores fragility packs everything in one.
(define (problem packing-demo)
  (:domain packing)
  (:objects vase glass book - item box1 box2 - box)
  (:init (handempty) (on_shelf vase) (on_shelf glass) (on_shelf book)
         (box_empty box1) (box_empty box2) (not_fragile book))
  (:goal (and (item_packed vase) (item_packed glass) (item_packed book))))
