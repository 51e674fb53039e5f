; A button that can be pressed once (issue 21, kind 3): press requires (not (pressed ?b)) and adds it.
; Without `pressed`, pressing the near button twice is a shortcut the teacher never takes.
(define (domain button)
  (:requirements :strips :typing :negative-preconditions)
  (:types button light room)
  (:predicates (at ?r - room) (connected ?from ?to - room) (in ?b - button ?r - room)
               (wired ?b - button ?l - light) (lit ?l - light) (pressed ?b - button))
  (:action walk
    :parameters (?from ?to - room)
    :precondition (and (at ?from) (connected ?from ?to))
    :effect (and (at ?to) (not (at ?from))))
  (:action press
    :parameters (?b - button ?l - light ?r - room)
    :precondition (and (at ?r) (in ?b ?r) (wired ?b ?l) (not (pressed ?b)))
    :effect (and (lit ?l) (pressed ?b))))
