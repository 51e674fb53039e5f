; Teaching problem 1: one fragile glass, free and with clear surroundings.
; The teacher grasps it from the top and places it (cost 5) instead of the cheaper
; horizontal grasp and drop (cost 3): a fragile item may not be dropped.
(define (problem robot-packing-train1)
  (:domain robot_packing)
  (:objects glass - item crate - box)
  (:init (handempty) (loose glass) (clear glass) (top_free glass) (box_empty crate)
         (= (total-cost) 0))
  (:goal (and (item_packed glass)))
  (:metric minimize (total-cost)))
