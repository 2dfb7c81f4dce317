"""Panda kinematics with Pinocchio, loaded from the env's own URDF.

Inverse kinematics follows the paper's use of TRAC-IK: seeded from a single configuration
(the robot's initial one), respecting joint limits, and returning the solution closest to
the seed. Not exploiting redundancy keeps demonstrations consistent, which makes them
easier to imitate. The solver is damped least squares on the SE(3) log error; random
restarts only run if the seeded solve fails.

The paper caps TRAC-IK at 10 ms. Here the cap is counted in iterations (400 in all, about
10 ms on our 2-core machine), so that the same seed gives the same answer however loaded
the machine is; a wall-clock cap remains as a safety net only.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from optimus_envs.planning import RobotState
from optimus_tamp.errors import InvalidInputError

TCP_FRAME = "panda_hand_tcp"


@dataclass(frozen=True)
class IKConfig:
    tolerance: float = 1e-5  # norm of the SE(3) log error (m / rad)
    damping: float = 1e-6
    max_iterations: int = 100  # per solve: the seeded one, then each restart
    max_restarts: int = 3
    # A safety net only: the iteration budget ends a solve within about a millisecond.
    # At 0.05 s a solve descheduled under load (two CI workers) hit the cap and a
    # straight-line approach came back infeasible, so plans depended on machine load.
    time_cap_s: float = 1.0


class PandaKinematics:
    """Forward and inverse kinematics of the arm (the fingers are held fixed)."""

    def __init__(
        self,
        urdf_path: Path,
        base_transform: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        tcp_frame: str = TCP_FRAME,
    ) -> None:
        self.model = pin.buildModelFromUrdf(str(urdf_path))
        self.data = self.model.createData()
        self.frame_id = self.model.getFrameId(tcp_frame)
        if self.frame_id >= self.model.nframes:
            raise InvalidInputError(f"{urdf_path} has no frame {tcp_frame!r}.")
        self.base = np.asarray(base_transform, float)
        self.base_inverse = np.linalg.inv(self.base)
        self.lower = np.asarray(lower, float)
        self.upper = np.asarray(upper, float)
        self.dof = len(self.lower)
        self._q = pin.neutral(self.model)

    @classmethod
    def from_robot_state(cls, robot: RobotState) -> PandaKinematics:
        """The kinematics the oracle describes (same URDF, base pose, limits and TCP)."""
        return cls(
            robot.urdf_path,
            robot.base_pose.matrix(),
            robot.joint_lower,
            robot.joint_upper,
            robot.eef_frame,
        )

    def _full(self, q: np.ndarray) -> np.ndarray:
        self._q[: self.dof] = q
        return self._q

    def fk(self, q: np.ndarray) -> np.ndarray:
        """World pose (4x4) of the TCP at arm configuration ``q``."""
        pin.framesForwardKinematics(self.model, self.data, self._full(q))
        return self.base @ self.data.oMf[self.frame_id].homogeneous

    def ik(
        self,
        target: np.ndarray,
        seed: np.ndarray,
        config: IKConfig | None = None,
        rng: np.random.Generator | None = None,
    ) -> np.ndarray | None:
        """A configuration reaching world pose ``target``, closest to ``seed``; None if none.

        The seeded solve runs first; ``config.max_restarts`` random restarts (from ``rng``)
        follow only if it fails.
        """
        config = config or IKConfig()
        deadline = time.perf_counter() + config.time_cap_s
        goal = pin.SE3(self.base_inverse @ target)
        solution = self._solve(goal, np.asarray(seed, float), config, deadline)
        if solution is not None:
            return solution
        rng = rng or np.random.default_rng(0)
        best = None
        for _ in range(config.max_restarts):
            if time.perf_counter() > deadline:
                break
            start = rng.uniform(self.lower, self.upper)
            candidate = self._solve(goal, start, config, deadline)
            if candidate is not None and (
                best is None or np.abs(candidate - seed).max() < np.abs(best - seed).max()
            ):
                best = candidate
        return best

    def _solve(
        self, goal: pin.SE3, start: np.ndarray, config: IKConfig, deadline: float
    ) -> np.ndarray | None:
        q = np.clip(start, self.lower, self.upper)
        for _ in range(config.max_iterations):
            pin.framesForwardKinematics(self.model, self.data, self._full(q))
            current_to_goal = self.data.oMf[self.frame_id].actInv(goal)
            error = pin.log6(current_to_goal).vector
            if np.linalg.norm(error) < config.tolerance:
                return q
            jacobian = pin.computeFrameJacobian(
                self.model, self.data, self._full(q), self.frame_id, pin.LOCAL
            )[:, : self.dof]
            jacobian = pin.Jlog6(current_to_goal) @ jacobian
            step = jacobian.T @ np.linalg.solve(
                jacobian @ jacobian.T + config.damping * np.eye(6), error
            )
            q = np.clip(q + step, self.lower, self.upper)
            if time.perf_counter() > deadline:
                return None
        return None

    def straight_line(
        self,
        start_q: np.ndarray,
        target: np.ndarray,
        step: float = 0.01,
        config: IKConfig | None = None,
    ) -> list[np.ndarray] | None:
        """Joint waypoints moving the TCP in a straight line from FK(start_q) to ``target``.

        Each waypoint's IK is seeded with the previous one (no restarts), so the path is
        continuous; None if a waypoint fails or the joints jump.
        """
        config = config or IKConfig()
        start = self.fk(start_q)
        distance = float(np.linalg.norm(target[:3, 3] - start[:3, 3]))
        count = max(2, int(np.ceil(distance / step)) + 1)
        relative = pin.log6(pin.SE3(np.linalg.inv(start) @ target)).vector
        path = [np.asarray(start_q, float)]
        for fraction in np.linspace(0.0, 1.0, count)[1:]:
            waypoint = start @ pin.exp6(fraction * relative).homogeneous
            deadline = time.perf_counter() + config.time_cap_s
            q = self._solve(pin.SE3(self.base_inverse @ waypoint), path[-1], config, deadline)
            if q is None or np.abs(q - path[-1]).max() > 0.2:
                return None
            path.append(q)
        return path
