(define (problem coffee-1) (:domain coffee) (:objects c1 - cup)
  (:init) (:goal (and (full c1))))
