(define (problem coffee-4) (:domain coffee) (:objects c1 c2 c3 - cup)
  (:init) (:goal (and (full c1) (full c3))))
