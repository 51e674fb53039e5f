; object of type 'drone', which is not declared
(define (problem deliver-one)
  (:domain delivery)
  (:objects kitchen - room
            b1 - box
            r2d2 - drone)
  (:init (at r2d2 hall) (in b1 hall) (free r2d2)
         (door hall kitchen) (door kitchen hall))
  (:goal (and (in b1 kitchen))))
