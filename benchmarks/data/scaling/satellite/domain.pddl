(define (domain satellite)
    (:requirements :equality :strips :typing)
    (:types
        direction instrument mode satellite - object
    )
    (:predicates (calibration_target ?i - instrument ?d - direction)  (have_image ?d - direction ?m - mode)  (on_board ?i - instrument ?s - satellite)  (pointing ?s - satellite ?d - direction)  (power_avail ?s - satellite)  (power_on ?i - instrument)  (supports ?i - instrument ?m - mode))
    (:action calibrate
        :parameters (?s - satellite ?i - instrument ?d - direction)
        :precondition (and (on_board ?i ?s) (calibration_target ?i ?d) (pointing ?s ?d) (power_on ?i))
        :effect (and )
    )
     (:action switch_off
        :parameters (?i - instrument ?s - satellite)
        :precondition (and (on_board ?i ?s) (power_on ?i))
        :effect (and (power_avail ?s) (not (power_on ?i)))
    )
     (:action switch_on
        :parameters (?i - instrument ?s - satellite)
        :precondition (and (on_board ?i ?s) (power_avail ?s))
        :effect (and (power_on ?i) (not (power_avail ?s)))
    )
     (:action take_image
        :parameters (?s - satellite ?d - direction ?i - instrument ?m - mode)
        :precondition (and (on_board ?i ?s) (supports ?i ?m) (power_on ?i) (pointing ?s ?d))
        :effect (have_image ?d ?m)
    )
     (:action turn_to
        :parameters (?s - satellite ?d_new - direction ?d_prev - direction)
        :precondition (and (pointing ?s ?d_prev) (not (= ?d_new ?d_prev)))
        :effect (and (pointing ?s ?d_new) (not (pointing ?s ?d_prev)))
    )
)
