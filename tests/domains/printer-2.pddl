(define (problem printer-2) (:domain printer) (:objects m1 m2 - part)
  (:init (queued m1) (queued m2)) (:goal (and (delivered m1) (delivered m2))))
