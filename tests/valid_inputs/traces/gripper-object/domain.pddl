; M~ of the IPC 1998 gripper without (carry ?o ?g), with '- object' on every argument
(define (domain gripper-strips)
   (:predicates (room ?r - object)
		(ball ?b - object)
		(gripper ?g - object)
		(at-robby ?r - object)
		(at ?b - object ?r - object)
		(free ?g - object))

   (:action move
       :parameters (?from - object ?to - object)
       :precondition (and  (room ?from) (room ?to) (at-robby ?from))
       :effect (and  (at-robby ?to)
		     (not (at-robby ?from))))



   (:action pick
       :parameters (?obj - object ?room - object ?gripper - object)
       :precondition  (and  (ball ?obj) (room ?room) (gripper ?gripper)
			    (at ?obj ?room) (at-robby ?room) (free ?gripper))
       :effect (and (not (at ?obj ?room))
		    (not (free ?gripper))))


   (:action drop
       :parameters (?obj - object  ?room - object ?gripper - object)
       :precondition  (and  (ball ?obj) (room ?room) (gripper ?gripper)
			    (at-robby ?room))
       :effect (and (at ?obj ?room)
		    (free ?gripper))))

