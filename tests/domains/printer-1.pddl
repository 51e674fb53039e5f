(define (problem printer-1) (:domain printer) (:objects m1 - part)
  (:init (queued m1)) (:goal (and (delivered m1))))
