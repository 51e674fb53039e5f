(define (problem keys-used-1) (:domain keys-used) (:objects k1 - key d1 - door r1 r2 - room)
  (:init (at r1) (key_at k1 r1) (opens k1 d1) (connects d1 r1 r2))
  (:goal (and (at r2))))
