; Teaching problem 3: two fragile items (vase, lamp) and a sturdy brick, two boxes.
; Neither fragile item may carry another item, so the teacher opens the second box
; (cost 12) rather than stacking on a fragile one in a single box (cost 11).
(define (problem robot-packing-train3)
  (:domain robot_packing)
  (:objects vase lamp brick - item crate carton - box)
  (:init (handempty) (loose vase) (loose lamp) (loose brick)
         (clear vase) (clear lamp) (clear brick)
         (top_free vase) (top_free lamp) (top_free brick)
         (box_empty crate) (box_empty carton) (not_fragile brick)
         (= (total-cost) 0))
  (:goal (and (item_packed vase) (item_packed lamp) (item_packed brick)))
  (:metric minimize (total-cost)))
