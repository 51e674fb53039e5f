(define (problem coffee-2) (:domain coffee) (:objects c1 c2 - cup)
  (:init) (:goal (and (full c1) (full c2))))
