(define (domain delivery)
    (:requirements :strips :typing)
    (:types
        box robot room - object
    )
    (:constants hall - room)
    (:predicates (at ?r - robot ?x - room)  (door ?x - room ?y - room)  (holding ?r - robot ?b - box)  (in ?b - box ?x - room))
    (:action drop
        :parameters (?r - robot ?b - box ?x - room)
        :precondition (and (at ?r ?x) (holding ?r ?b))
        :effect (and (in ?b ?x) (not (holding ?r ?b)))
    )
     (:action move
        :parameters (?r - robot ?from - room ?to - room)
        :precondition (and (at ?r ?from) (door ?from ?to))
        :effect (and (at ?r ?to) (not (at ?r ?from)))
    )
     (:action pick
        :parameters (?r - robot ?b - box ?x - room)
        :precondition (and (at ?r ?x) (in ?b ?x))
        :effect (and (holding ?r ?b) (not (in ?b ?x)))
    )
)
