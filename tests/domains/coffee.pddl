; Coffee: a cup must be clean before coffee is poured into it (docs/spec.md §3's example).
(define (domain coffee)
  (:requirements :strips :typing)
  (:types cup)
  (:predicates (clean ?c - cup) (full ?c - cup))
  (:action wash :parameters (?c - cup) :precondition (and) :effect (and (clean ?c)))
  (:action pour :parameters (?c - cup) :precondition (and (clean ?c)) :effect (and (full ?c))))
