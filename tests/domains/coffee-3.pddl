(define (problem coffee-3) (:domain coffee) (:objects c1 c2 - cup)
  (:init) (:goal (and (full c1))))
