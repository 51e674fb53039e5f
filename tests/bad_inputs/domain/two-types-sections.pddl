; (:types ...) twice
(define (domain delivery)
  (:requirements :strips :typing)
  (:types room box robot - object)
  (:types crate - box)
  (:constants hall - room)
  (:predicates (at ?r - robot ?x - room)
               (in ?b - box ?x - room)
               (holding ?r - robot ?b - box)
               (free ?r - robot)
               (door ?x ?y - room))
  (:action move
    :parameters (?r - robot ?from ?to - room)
    :precondition (and (at ?r ?from) (door ?from ?to))
    :effect (and (at ?r ?to) (not (at ?r ?from))))
  (:action pick
    :parameters (?r - robot ?b - box ?x - room)
    :precondition (and (at ?r ?x) (in ?b ?x) (free ?r))
    :effect (and (holding ?r ?b) (not (in ?b ?x)) (not (free ?r))))
  (:action drop
    :parameters (?r - robot ?b - box ?x - room)
    :precondition (and (at ?r ?x) (holding ?r ?b))
    :effect (and (in ?b ?x) (free ?r) (not (holding ?r ?b)))))
