"""Solver settings, grouped by the component they tune."""

from __future__ import annotations

from dataclasses import dataclass, field

from optimus_tamp.geometry.kinematics import IKConfig
from optimus_tamp.geometry.motion import MotionConfig
from optimus_tamp.geometry.timing import TimingConfig
from optimus_tamp.symbolic.search import SearchConfig


@dataclass(frozen=True)
class BindingConfig:
    approach_distance: float = 0.08  # m, vertical approach and retreat
    # Under a board (a shelf rung, Surface.clearance_above), the hand approaches
    # horizontally instead: from outside the support's footprint plus ``side_exit_margin``
    # at ``side_lift`` above the grasp, then down onto it; the retreat is the reverse.
    side_lift: float = 0.03
    side_exit_margin: float = 0.04
    # A grasp counts as horizontal within this angle of the horizontal plane (deg).
    side_max_tilt_deg: float = 25.0
    # Side grasps tried per pick, and IK restarts for their first pose: reaching low and
    # level into a shelf is a small corner of the arm's workspace, and the seed (home)
    # is far from it.
    max_side_grasp_candidates: int = 16
    side_ik_restarts: int = 10
    # Motions into a side approach skip OMPL's simplifier: past a shelf's boards one of
    # its passes ran 8,000-13,000 collision checks (it checks its budget only between
    # passes), most of a binding's time, and our own shortcutting follows anyway.
    side_simplify: bool = False
    max_grasp_candidates: int = 8
    max_placement_candidates: int = 8
    straight_line_step: float = 0.01  # m between approach IK waypoints
    max_backtracks: int = 12  # per binding, before handing what it learnt back to the search
    time_share: float = 0.4  # of the remaining budget one binding may use (at least 1 s)


@dataclass(frozen=True)
class SolverConfig:
    """Anytime TAMP within a time budget, stopping early once ``patience`` successive
    bindings improve the best cost by less than ``min_improvement`` (relative), or when no
    skeleton can beat it.

    The budget grows with the scene: ``budget_s`` covers up to two movable objects and each
    further one adds ``budget_per_object_s`` (5 s for Stack, 10 s for four objects), since
    a flat budget runs out of time replanning mid-task on the larger scenes
    (``benchmarks/tamp_success.py`` measures both; docs/performance.md).
    ``budget_per_object_s=0`` gives a flat budget.
    """

    budget_s: float = 5.0
    budget_per_object_s: float = 2.5
    patience: int = 2
    min_improvement: float = 0.02
    max_iterations: int = 40
    control_dt: float = 0.05
    approach_timing: TimingConfig = field(
        default_factory=lambda: TimingConfig(velocity_scale=0.15, acceleration_scale=0.15)
    )
    search: SearchConfig = field(default_factory=SearchConfig)
    ik: IKConfig = field(default_factory=IKConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)
    timing: TimingConfig = field(default_factory=TimingConfig)
    binding: BindingConfig = field(default_factory=BindingConfig)

    def budget_for(self, num_objects: int) -> float:
        """The planning budget (s) for a scene with ``num_objects`` movable objects."""
        return self.budget_s + self.budget_per_object_s * max(0, num_objects - 2)
