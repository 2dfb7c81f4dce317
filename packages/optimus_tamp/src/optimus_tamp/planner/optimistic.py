"""Build the optimistic symbolic problem from a :class:`WorldState` (the focused algorithm).

Every stream instance whose inputs exist gets one *optimistic* output: a placeholder
object (``#g3``, ``#p7``, ``#q12``) standing for a value the stream may produce later.
Placeholders feed further streams (an IK placeholder for a placement placeholder), up to
``max_level`` stream applications deep, exactly as PDDLStream's optimistic instantiation.
The search then plans over real and optimistic objects alike; binding replaces the
placeholders on the chosen skeleton with real values.

Streams (domain -> certified):

- ``sample-grasp(o)`` -> ``Grasp(o, g)``
- ``sample-placement(o, r, pr)`` for ``Stackable(o, r)``, ``Pose(r, pr)`` ->
  ``Pose(o, p)``, ``Supported(o, p, r, pr)``
- ``inverse-kinematics(o, p, g)`` for ``Pose(o, p)``, ``Grasp(o, g)`` -> ``Conf(q)``,
  ``Kin(o, p, g, q)`` (the approach and retreat are part of the value)
- ``plan-free-motion(q1, q2)`` -> ``FreeMotion(q1, q2)``
- ``plan-holding-motion(q1, q2, o, g)`` for ``Kin(o, _, g, q1)``, ``Kin(o, _, g, q2)`` ->
  ``HoldingMotion(q1, q2, o, g)``

Placements onto a *block* are instantiated only for the goal's ``On`` pairs; placements
onto surfaces always are (that is where objects go when moved out of the way). This keeps
the optimistic problem linear in the number of blocks instead of factorial.

Each stream instance has a structural *key* that does not depend on placeholder names, so
failures recorded in one iteration penalise the same instance in the next.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

from optimus_envs.planning import BoxGeometry, WorldState
from optimus_tamp.errors import InvalidInputError
from optimus_tamp.symbolic.formulas import Atom
from optimus_tamp.symbolic.grounding import COST_SCALE, Problem

INITIAL_CONF = "q_init"
HELD_GRASP = "grasp:held"

StreamKey = tuple


@dataclass(frozen=True)
class Placeholder:
    name: str
    kind: str  # "grasp" | "pose" | "conf"
    stream: str
    inputs: tuple[str, ...]
    key: StreamKey
    level: int


@dataclass(frozen=True)
class Blocker:
    """Learnt from a failed binding: ``blocker`` at ``blocker_pose`` makes every candidate
    of ``kind`` (pick or place) of ``obj`` at ``pose`` collide. Poses are stream keys."""

    kind: str
    blocker: str
    blocker_pose: StreamKey
    obj: str
    pose: StreamKey


@dataclass
class OptimisticProblem:
    problem: Problem
    placeholders: dict[str, Placeholder]
    initial_support: dict[str, str]  # movable -> support name at the start
    surface_names: tuple[str, ...]

    def key_of(self, name: str) -> StreamKey:
        return self.placeholders[name].key if name in self.placeholders else ("real", name)


@dataclass
class FailureMemory:
    """Failure counts per stream-instance key, carried across solver iterations."""

    counts: dict[StreamKey, int] = field(default_factory=lambda: defaultdict(int))
    blockers: set[Blocker] = field(default_factory=set)
    penalty: int = 2 * COST_SCALE  # cost added per failure to actions using the output
    disable_after: int = 4

    def record(self, key: StreamKey) -> None:
        self.counts[key] += 1

    def record_blocker(self, blocker: Blocker) -> None:
        self.blockers.add(blocker)

    def disabled(self, key: StreamKey) -> bool:
        return self.counts.get(key, 0) >= self.disable_after

    def cost(self, key: StreamKey) -> int:
        return self.counts.get(key, 0) * self.penalty


def initial_pose_name(obj: str) -> str:
    return f"pose0:{obj}"


def surface_pose_name(surface: str) -> str:
    return f"pose:{surface}"


def find_initial_support(world: WorldState, obj: str, tolerance: float = 0.006) -> str | None:
    """The surface or block ``obj`` rests on: its lowest point touches that support's top
    face and its origin lies over the support's footprint. Only blocks support others."""
    target = world.object(obj)
    rotation = target.pose.rotation_matrix()
    bottom = target.pose.position[2] - target.geometry.vertical_extent(rotation)[0]
    candidates: list[tuple[float, str]] = []
    for other in world.objects:
        if other.name == obj or not isinstance(other.geometry, BoxGeometry):
            continue
        other_rotation = other.pose.rotation_matrix()
        top = other.pose.position[2] + other.geometry.vertical_extent(other_rotation)[1]
        local = other_rotation.T @ (target.pose.position - other.pose.position)
        vertical = int(np.argmax(np.abs(other_rotation[2])))
        inside = all(
            abs(local[a]) <= other.geometry.half_extents[a] for a in range(3) if a != vertical
        )
        if inside and abs(bottom - top) < tolerance:
            candidates.append((abs(bottom - top), other.name))
    for surface in world.surfaces:
        offset = target.pose.position[:2] - surface.pose.position[:2]
        inside = bool(np.all(np.abs(offset) <= surface.half_extents[:2]))
        if inside and abs(bottom - surface.top_z) < tolerance:
            candidates.append((abs(bottom - surface.top_z), surface.name))
    return min(candidates)[1] if candidates else None


class OptimisticProblemBuilder:
    """Turns a world state (plus failure memory) into an :class:`OptimisticProblem`."""

    def __init__(self, world: WorldState, max_level: int | None = None) -> None:
        self.world = world
        self.movables = tuple(o.name for o in world.objects)
        self.surfaces = tuple(s.name for s in world.surfaces)
        self.max_level = max_level if max_level is not None else len(self.movables) + 1
        self.initial_support = {
            o: s for o in self.movables if (s := find_initial_support(world, o)) is not None
        }
        for fact in world.goal:
            if fact[0] != "On" or len(fact) != 3:
                raise InvalidInputError(
                    f"Unsupported goal fact {fact}; the domain supports On(o, r)."
                )
            if fact[1] not in self.movables or fact[2] not in (*self.movables, *self.surfaces):
                raise InvalidInputError(f"Goal fact {fact} names an unknown object or support.")

    def build(self, failures: FailureMemory) -> OptimisticProblem:
        objects: dict[str, str] = {o: "movable" for o in self.movables}
        objects |= {s: "surface" for s in self.surfaces}
        static: set[Atom] = set()
        init: set[Atom] = {("CanMove",), ("AtConf", INITIAL_CONF)}
        held = self.world.held_object
        objects[INITIAL_CONF] = "conf"
        static.add(("Conf", INITIAL_CONF))
        poses: dict[str, list[str]] = defaultdict(list)
        level: dict[str, int] = {}
        placeholders: dict[str, Placeholder] = {}

        def new(kind: str, stream: str, inputs: tuple[str, ...], key: StreamKey) -> str | None:
            if failures.disabled(key):
                return None
            name = f"#{kind[0]}{len(placeholders)}"
            lvl = 1 + max((level.get(i, 0) for i in inputs), default=0)
            placeholders[name] = Placeholder(name, kind, stream, inputs, key, lvl)
            level[name] = lvl
            objects[name] = kind
            return name

        def key(name: str) -> StreamKey:
            return placeholders[name].key if name in placeholders else ("real", name)

        for surface in self.surfaces:
            pose = surface_pose_name(surface)
            objects[pose] = "pose"
            static |= {("IsSurface", surface), ("Pose", surface, pose)}
            init.add(("AtPose", surface, pose))
            poses[surface].append(pose)
        for obj in self.movables:
            pose = initial_pose_name(obj)
            objects[pose] = "pose"
            static.add(("Pose", obj, pose))
            poses[obj].append(pose)
            if obj == held:
                continue
            init.add(("AtPose", obj, pose))
            support = self.initial_support.get(obj)
            if support is not None:
                support_pose = (
                    surface_pose_name(support)
                    if support in self.surfaces
                    else initial_pose_name(support)
                )
                static.add(("Supported", obj, pose, support, support_pose))

        stackable = {(o, s) for o in self.movables for s in self.surfaces}
        stackable |= {(f[1], f[2]) for f in self.world.goal if f[2] in self.movables}
        static |= {("Stackable", o, r) for o, r in stackable}

        grasps: dict[str, list[str]] = defaultdict(list)
        kin_confs: dict[tuple[str, str], list[str]] = defaultdict(list)
        if held is None:
            init.add(("HandEmpty",))
        else:
            # Replanning mid-grasp: the current grasp is a real object, and the current
            # configuration starts a holding motion.
            objects[HELD_GRASP] = "grasp"
            static.add(("Grasp", held, HELD_GRASP))
            init.add(("AtGrasp", held, HELD_GRASP))
            grasps[held].append(HELD_GRASP)
            kin_confs[(held, HELD_GRASP)].append(INITIAL_CONF)
        for obj in self.movables:
            grasp = new("grasp", "sample-grasp", (obj,), ("sample-grasp", obj))
            if grasp is not None:
                grasps[obj].append(grasp)
                static.add(("Grasp", obj, grasp))

        # Placements to a fixpoint, one optimistic output per (o, r, pr), up to max_level.
        frontier = True
        seen: set[tuple[str, str, str]] = set()
        while frontier:
            frontier = False
            for obj, support in sorted(stackable):
                for support_pose in list(poses[support]):
                    if (obj, support, support_pose) in seen:
                        continue
                    seen.add((obj, support, support_pose))
                    if level.get(support_pose, 0) + 1 > self.max_level:
                        continue
                    stream_key = ("sample-placement", obj, support, key(support_pose))
                    pose = new("pose", "sample-placement", (obj, support, support_pose), stream_key)
                    if pose is None:
                        continue
                    poses[obj].append(pose)
                    static |= {("Pose", obj, pose), ("Supported", obj, pose, support, support_pose)}
                    frontier = True

        confs = [INITIAL_CONF]
        for obj in self.movables:
            for pose in poses[obj]:
                for grasp in grasps[obj]:
                    stream_key = ("inverse-kinematics", obj, key(pose), key(grasp))
                    conf = new("conf", "inverse-kinematics", (obj, pose, grasp), stream_key)
                    if conf is None:
                        continue
                    confs.append(conf)
                    kin_confs[(obj, grasp)].append(conf)
                    static |= {("Conf", conf), ("Kin", obj, pose, grasp, conf)}
        for q1 in confs:
            for q2 in confs:
                if q1 != q2:
                    static.add(("FreeMotion", q1, q2))
        for (obj, grasp), group in kin_confs.items():
            for q1 in group:
                for q2 in group:
                    if q1 != q2:
                        static.add(("HoldingMotion", q1, q2, obj, grasp))

        # Learnt collisions, as static facts over this iteration's pose objects.
        pose_of_key = {key(p): p for pose_list in poses.values() for p in pose_list}
        for learnt in failures.blockers:
            blocker_pose, pose = pose_of_key.get(learnt.blocker_pose), pose_of_key.get(learnt.pose)
            if blocker_pose is not None and pose is not None:
                predicate = "BlocksPick" if learnt.kind == "pick" else "BlocksPlace"
                static.add((predicate, learnt.blocker, blocker_pose, learnt.obj, pose))

        def action_penalty(name: str, arguments: tuple[str, ...]) -> int:
            return sum(failures.cost(key(a)) for a in arguments if a in placeholders)

        def cost_function(function: str, arguments: tuple[str, ...]) -> float:
            # Every configuration but the initial one is optimistic, with no value yet:
            # 0 is a lower bound on the joint distance of any move.
            return 0.0

        problem = Problem(
            objects=objects,
            static_facts=static,
            init=init,
            goal=tuple(tuple(f) for f in self.world.goal),
            cost_function=cost_function,
            action_penalty=action_penalty,
        )
        return OptimisticProblem(problem, placeholders, self.initial_support, self.surfaces)
