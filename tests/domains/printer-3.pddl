; m1 was printed long ago and is already cool; m2 is printed now.
(define (problem printer-3) (:domain printer) (:objects m1 m2 - part)
  (:init (printed m1) (cool m1) (queued m2)) (:goal (and (delivered m1) (delivered m2))))
