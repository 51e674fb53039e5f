; Teaching problem 4: two sturdy items (a drill with cluttered surroundings, a can)
; and a fragile egg, one box. The teacher drops the drill, drops the can onto it and
; places the egg on top (cost 10): two sturdy items dropped one onto the other.
(define (problem robot-packing-train4)
  (:domain robot_packing)
  (:objects drill can egg - item crate - box)
  (:init (handempty) (loose drill) (loose can) (loose egg)
         (clear can) (clear egg) (top_free drill) (top_free egg)
         (box_empty crate) (not_fragile drill) (not_fragile can)
         (= (total-cost) 0))
  (:goal (and (item_packed drill) (item_packed can) (item_packed egg)))
  (:metric minimize (total-cost)))
