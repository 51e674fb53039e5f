; a disjunctive goal
(define (problem deliver-one)
  (:domain delivery)
  (:objects kitchen - room
            b1 - box
            r2d2 - robot)
  (:init (at r2d2 hall) (in b1 hall) (free r2d2)
         (door hall kitchen) (door kitchen hall))
  (:goal (or (in b1 kitchen) (holding r2d2 b1))))
