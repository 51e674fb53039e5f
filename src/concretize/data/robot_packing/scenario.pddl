; The standard scenario (Fig. 3): one box; the cup is fragile, the tin is not.
; Both stand with clear surroundings; the tin stands in a container whose button
; must be pressed before it can be grasped from the top. In M~ the cheapest plan
; grasps both items horizontally and drops them (cost 5); in M* the cup may be
; neither dropped nor stacked on, so the tin goes first and the cup is placed on it.
(define (problem robot-packing-scenario)
  (:domain robot_packing)
  (:objects cup tin - item box1 - box bin - container)
  (:init (handempty) (loose cup) (loose tin) (clear cup) (clear tin)
         (top_free cup) (in_container tin bin) (box_empty box1)
         (not_fragile tin) (= (total-cost) 0))
  (:goal (and (item_packed cup) (item_packed tin)))
  (:metric minimize (total-cost)))
