"""The TAMP expert solves episodes end to end through the env's own action space."""

import gymnasium as gym
import numpy as np
import pytest

from optimus_envs.control.gripper import closing_steps
from optimus_tamp.execution.expert import ExpertFailure, TampExpert
from optimus_tamp.planner.results import SegmentKind


def _run(env, seed):
    _, info = env.reset(seed=seed)
    assert info["expert"]["status"] == "executing"
    kinds = []
    while True:
        action = env.expert_action()
        assert env.action_space.contains(action)
        kinds.append(env._steps[min(env._cursor, len(env._steps)) - 1].kind)
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return info, kinds


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_expert_solves_stack_in_task_space(seed):
    env = TampExpert(gym.make("Optimus/Stack-v0", obs_type="state"))
    info, kinds = _run(env, seed)
    assert info["is_success"]
    assert SegmentKind.GRASP in kinds and SegmentKind.RELEASE in kinds
    expert = info["expert"]
    assert expert["status"] == "done" and expert["replans"] == 0
    assert 0 < expert["plan_time_s"] < 5.0 and expert["cost"] > 0
    assert expert["skeleton"][1].startswith("(pick cube_1")
    assert expert["compute_time_s"] / expert["actions"] < 0.01


def test_expert_solves_stack_in_joint_space():
    env = TampExpert(
        gym.make("Optimus/Stack-v0", obs_type="state", control_mode="joint_delta_position")
    )
    info, _ = _run(env, 0)
    assert info["is_success"]


@pytest.mark.parametrize("stall", [2, 5, 9])
def test_grasp_and_release_stall_for_the_configured_steps(stall):
    env = TampExpert(gym.make("Optimus/Stack-v0", obs_type="state"), stall_steps=stall)
    env.reset(seed=0)
    kinds = [step.kind for step in env._steps]
    # A grasp also waits until the fingers can have closed on the block (5 steps for 4 cm).
    (grasp,) = [s for s in env.plan.segments if s.kind == SegmentKind.GRASP]
    closing = closing_steps(grasp.grasp_width, env.unwrapped.model.opt.timestep * 25)
    assert closing == 5
    assert kinds.count(SegmentKind.GRASP) == max(stall, closing)
    assert kinds.count(SegmentKind.RELEASE) == stall


def test_task_space_actions_follow_the_planned_tcp():
    env = TampExpert(gym.make("Optimus/Stack-v0", obs_type="state"))
    env.reset(seed=3)
    base = env.unwrapped
    worst = 0.0
    for _ in range(40):
        target = env._kinematics.fk(env._steps[env._cursor].q)[:3, 3]
        env.step(env.expert_action())
        worst = max(worst, np.linalg.norm(base.control_reference()[:3, 3] - target))
    assert worst < 1e-3  # the controller's reference lands on every planned pose


def test_expert_without_a_plan_fails_loudly():
    env = TampExpert(gym.make("Optimus/Stack-v0", obs_type="state"), budget_s=1e-6)
    _, info = env.reset(seed=0)
    assert info["expert"]["status"] == "failed" and info["expert"]["failure"]
    with pytest.raises(ExpertFailure, match="no plan"):
        env.expert_action()


def test_expert_rejects_non_optimus_envs():
    with pytest.raises(TypeError, match="Optimus env"):
        TampExpert(gym.make("CartPole-v1"))


def test_expert_replans_when_the_grasp_misses():
    env = TampExpert(gym.make("Optimus/Stack-v0", obs_type="state"))
    env.reset(seed=0)
    base = env.unwrapped
    while env._steps[env._cursor].kind != SegmentKind.APPROACH:
        env.step(env.expert_action())
    # Slide cube_1 10 cm away while the hand comes down: the fingers will close on air.
    slot = base.index.object_slot("cube_1")
    address = base.index.object_qpos[slot]
    base.data.qpos[address : address + 2] += [0.0, 0.1 if base.data.qpos[address + 1] < 0 else -0.1]
    info = {}
    for _ in range(400):
        _, _, terminated, truncated, info = env.step(env.expert_action())
        if terminated or truncated:
            break
    assert info["is_success"]
    assert info["expert"]["replans"] >= 1
    assert "did not hold" in info["expert"]["replan_reasons"][0]


def test_expert_holds_still_when_the_goal_already_holds():
    """A replan that finds nothing left to do (the planner sees the tower built, the env
    does not yet call it a success) holds the arm still with the gripper open."""
    import mujoco

    env = TampExpert(gym.make("Optimus/Stack-v0", obs_type="state"))
    env.reset(seed=0)
    base = env.unwrapped
    base_block = base.index.object_qpos[base.index.object_slot("cube_0")]
    top_block = base.index.object_qpos[base.index.object_slot("cube_1")]
    base.data.qpos[top_block : top_block + 7] = base.data.qpos[base_block : base_block + 7]
    base.data.qpos[top_block + 2] += 0.025 + 0.02
    mujoco.mj_forward(base.model, base.data)
    env._replan(initial=False)
    assert env.expert.status == "executing" and env.plan.segments == ()
    assert len(env._steps) == env.stall_steps
    action = env.expert_action()
    assert action[-1] == -1.0 and np.abs(action[:6]).max() < 0.05
