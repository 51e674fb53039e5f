; Teaching problem 2: a fragile bowl and a sturdy book, one box. The teacher drops the
; book and places the bowl on it (cost 7); dropping the bowl onto the book, or the
; book onto the bowl, would be cheaper (cost 5).
(define (problem robot-packing-train2)
  (:domain robot_packing)
  (:objects bowl book - item crate - box)
  (:init (handempty) (loose bowl) (loose book) (clear bowl) (clear book)
         (top_free bowl) (top_free book) (box_empty crate) (not_fragile book)
         (= (total-cost) 0))
  (:goal (and (item_packed bowl) (item_packed book)))
  (:metric minimize (total-cost)))
