(define (problem keys-used-2) (:domain keys-used) (:objects k1 k2 - key d1 d2 - door r1 r2 r3 - room)
  (:init (at r1) (key_at k1 r1) (key_at k2 r1) (opens k1 d1) (opens k2 d2) (connects d1 r1 r2) (connects d2 r2 r3))
  (:goal (and (at r3))))
