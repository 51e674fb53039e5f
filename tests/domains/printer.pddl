; The paper's manufacturing example: a printed part is hot and must be cooled
; (apply_coolant) before it may be delivered; the robot's model lacks `cool`.
(define (domain printer)
  (:requirements :strips :typing)
  (:types part)
  (:predicates (queued ?p - part) (printed ?p - part) (wet ?p - part) (cool ?p - part) (delivered ?p - part))
  (:action print :parameters (?p - part) :precondition (and (queued ?p))
     :effect (and (printed ?p) (not (queued ?p))))
  (:action apply_coolant :parameters (?p - part) :precondition (and (printed ?p))
     :effect (and (wet ?p) (cool ?p)))
  (:action deliver :parameters (?p - part) :precondition (and (printed ?p) (cool ?p))
     :effect (and (delivered ?p))))
