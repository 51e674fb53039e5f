; The valid base of the cost cases: the delivery robot, each move costing what the problem says.
(define (domain delivery-costs)
  (:requirements :strips :typing :action-costs)
  (:types room box robot - object)
  (:predicates (at ?r - robot ?x - room)
               (in ?b - box ?x - room)
               (holding ?r - robot ?b - box)
               (free ?r - robot)
               (door ?x ?y - room))
  (:functions (distance ?x ?y - room) (total-cost))
  (:action move
    :parameters (?r - robot ?from ?to - room)
    :precondition (and (at ?r ?from) (door ?from ?to))
    :effect (and (at ?r ?to) (not (at ?r ?from)) (increase (total-cost) (distance ?from ?to))))
  (:action pick
    :parameters (?r - robot ?b - box ?x - room)
    :precondition (and (at ?r ?x) (in ?b ?x) (free ?r))
    :effect (and (holding ?r ?b) (not (in ?b ?x)) (not (free ?r)) (increase (total-cost) 1)))
  (:action drop
    :parameters (?r - robot ?b - box ?x - room)
    :precondition (and (at ?r ?x) (holding ?r ?b))
    :effect (and (in ?b ?x) (free ?r) (not (holding ?r ?b)) (increase (total-cost) 1))))
