; (:objects ...) after (:init ...) and (:goal ...): as planners read it
(define (problem deliver-one)
  (:domain delivery)
  (:init (at r2d2 hall) (in b1 hall) (free r2d2)
         (door hall kitchen) (door kitchen hall))
  (:goal (and (in b1 kitchen)))
  (:objects kitchen - room
            b1 - box
            r2d2 - robot))
