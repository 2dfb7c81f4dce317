; The Optimus pick-and-place TAMP domain (PDDLStream style, absolute poses).
;
; Static facts such as Grasp, Supported, Kin and the motion facts are certified by
; streams (optimus_tamp.streams); the solver plans with optimistic stream outputs and
; binds them along the plan skeleton afterwards.
;
; Costs: moves cost the infinity-norm joint distance ||q1 - q2||, manipulation actions
; cost 1 (the paper's cost-minimizing formulation). `pull`/`open` for articulated
; objects slot in as further actions with their own streams.
(define (domain optimus-pick-place)
  (:requirements :strips :typing :negative-preconditions :derived-predicates
                 :existential-preconditions :disjunctive-preconditions :action-costs
                 :numeric-fluents)
  (:types
    support pose grasp conf - object
    movable surface - support)

  (:predicates
    ; static, from the problem
    (Stackable ?o - movable ?r - support)
    (IsSurface ?r - support)
    ; static, certified by streams
    (Pose ?o - support ?p - pose)
    (Grasp ?o - movable ?g - grasp)
    (Supported ?o - movable ?p - pose ?r - support ?pr - pose)
    (Conf ?q - conf)
    (Kin ?o - movable ?p - pose ?g - grasp ?q - conf)
    (FreeMotion ?q1 - conf ?q2 - conf)
    ; static, learnt when binding finds that an object in the way makes every pick (place)
    ; of ?o at ?p collide: the negative outcome of a collision-test stream
    (BlocksPick ?o2 - movable ?p2 - pose ?o - movable ?p - pose)
    (BlocksPlace ?o2 - movable ?p2 - pose ?o - movable ?p - pose)
    (HoldingMotion ?q1 - conf ?q2 - conf ?o - movable ?g - grasp)
    ; fluents
    (AtPose ?o - support ?p - pose)
    (AtGrasp ?o - movable ?g - grasp)
    (AtConf ?q - conf)
    (HandEmpty)
    (CanMove)
    ; derived
    (On ?o - movable ?r - support)
    (Holding ?o - movable)
    (Free ?r - support)
    (PickBlocked ?o - movable ?p - pose)
    (PlaceBlocked ?o - movable ?p - pose))

  (:functions
    (total-cost)
    (move-cost ?q1 - conf ?q2 - conf))

  (:derived (On ?o - movable ?r - support)
    (exists (?p - pose ?pr - pose)
      (and (Supported ?o ?p ?r ?pr) (AtPose ?o ?p) (AtPose ?r ?pr))))

  (:derived (Holding ?o - movable)
    (exists (?g - grasp) (AtGrasp ?o ?g)))

  ; Surfaces hold any number of objects; a block supports one object at a time.
  (:derived (Free ?r - support)
    (or (IsSurface ?r)
        (not (exists (?o2 - movable) (On ?o2 ?r)))))

  (:derived (PickBlocked ?o - movable ?p - pose)
    (exists (?o2 - movable ?p2 - pose) (and (BlocksPick ?o2 ?p2 ?o ?p) (AtPose ?o2 ?p2))))

  (:derived (PlaceBlocked ?o - movable ?p - pose)
    (exists (?o2 - movable ?p2 - pose) (and (BlocksPlace ?o2 ?p2 ?o ?p) (AtPose ?o2 ?p2))))

  (:action move_free
    :parameters (?q1 - conf ?q2 - conf)
    :precondition (and (FreeMotion ?q1 ?q2) (AtConf ?q1) (HandEmpty) (CanMove))
    :effect (and (AtConf ?q2) (not (AtConf ?q1)) (not (CanMove))
                 (increase (total-cost) (move-cost ?q1 ?q2))))

  (:action move_holding
    :parameters (?q1 - conf ?q2 - conf ?o - movable ?g - grasp)
    :precondition (and (HoldingMotion ?q1 ?q2 ?o ?g) (AtConf ?q1) (AtGrasp ?o ?g) (CanMove))
    :effect (and (AtConf ?q2) (not (AtConf ?q1)) (not (CanMove))
                 (increase (total-cost) (move-cost ?q1 ?q2))))

  (:action pick
    :parameters (?o - movable ?p - pose ?g - grasp ?q - conf)
    :precondition (and (Kin ?o ?p ?g ?q) (AtPose ?o ?p) (HandEmpty) (AtConf ?q) (Free ?o)
                       (not (PickBlocked ?o ?p)))
    :effect (and (AtGrasp ?o ?g) (CanMove) (not (AtPose ?o ?p)) (not (HandEmpty))
                 (increase (total-cost) 1)))

  (:action place
    :parameters (?o - movable ?p - pose ?r - support ?pr - pose ?g - grasp ?q - conf)
    :precondition (and (Kin ?o ?p ?g ?q) (Supported ?o ?p ?r ?pr) (AtPose ?r ?pr)
                       (AtGrasp ?o ?g) (AtConf ?q) (Free ?r) (not (PlaceBlocked ?o ?p)))
    :effect (and (AtPose ?o ?p) (HandEmpty) (CanMove) (not (AtGrasp ?o ?g))
                 (increase (total-cost) 1)))
)
