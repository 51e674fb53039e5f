; b1 is a box, (at ...) wants a robot
(define (problem deliver-one)
  (:domain delivery)
  (:objects kitchen - room
            b1 - box
            r2d2 - robot)
  (:init (at b1 hall) (in b1 hall) (free r2d2)
         (door hall kitchen) (door kitchen hall))
  (:goal (and (in b1 kitchen))))
