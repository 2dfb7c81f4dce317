"""The Shelf family: its scene, exact restores, receptacle splits and success."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import optimus_envs
from optimus_envs.env import OptimusEnv
from optimus_envs.scene.elements import RUNG_NAMES, ShelfSpec
from optimus_envs.tasks import shelf

SHELF_IDS = [i for i in optimus_envs.ENV_IDS if "/Shelf" in i]


def test_the_shelf_family_is_registered():
    assert SHELF_IDS == [
        "Optimus/ShelfPick-1-v0",
        "Optimus/ShelfPick-19-v0",
        "Optimus/ShelfPick-72-v0",
        "Optimus/ShelfReceptacle-v0",
    ]


def test_the_shelf_is_three_rungs_two_walls_and_a_back_panel():
    spec = shelf.SHELF
    rungs, walls = spec.rungs(), spec.walls()
    assert tuple(r.name for r in rungs) == RUNG_NAMES
    assert {w.name for w in walls} == {"shelf_wall_left", "shelf_wall_right", "shelf_back"}
    for rung in rungs:
        assert 2 * rung.half_extents[1] == pytest.approx(0.5)
        assert 2 * rung.half_extents[0] == pytest.approx(0.25)
    tops = [r.top_z for r in rungs]
    assert tops[0] == pytest.approx(spec.base_z + spec.board_thickness)
    # A hand from above (about 0.2 m of hand and wrist over an object) cannot fit.
    assert spec.clearance == pytest.approx(0.3067, abs=1e-3)
    assert [r.clearance_above for r in rungs[:2]] == [pytest.approx(spec.clearance)] * 2
    assert rungs[2].clearance_above is None
    assert {r.support_group for r in rungs} == {"shelf_rungs"}
    assert max(w.center[2] + w.half_extents[2] for w in walls) == pytest.approx(spec.base_z + 1.0)


def test_the_oracle_sees_the_rungs_and_their_clearance():
    env = optimus_envs.make("Optimus/ShelfPick-1-v0", obs_type="state")
    try:
        env.reset(seed=0)
        world = env.unwrapped.oracle()
        assert world.goal == (("On", "object", "rung_middle"),)
        bottom = world.surface("rung_bottom")
        assert bottom.clearance_above == pytest.approx(shelf.SHELF.clearance)
        assert world.surface("table").clearance_above is None
        position = world.object("object").pose.position
        (cx, cy, _), (hx, hy, _) = bottom.pose.position, bottom.half_extents
        assert abs(position[0] - cx) < hx and abs(position[1] - cy) < hy
        assert position[2] == pytest.approx(bottom.top_z, abs=0.005)
        names = env.unwrapped.collision_world().entity_names
        assert {"shelf_wall_left", "shelf_wall_right", "shelf_back", *RUNG_NAMES} <= set(names)
    finally:
        env.close()


@pytest.mark.parametrize("env_id", ["Optimus/ShelfPick-19-v0", "Optimus/ShelfReceptacle-v0"])
def test_a_mid_episode_state_restores_exactly(env_id):
    env = optimus_envs.make(env_id, obs_type="state")
    try:
        rng = np.random.default_rng(0)
        env.reset(seed=4)
        for action in rng.uniform(-1, 1, (10, 7)):
            env.step(action)
        saved = env.unwrapped.get_sim_state()
        actions = rng.uniform(-1, 1, (10, 7))
        first = [env.step(a)[0]["environment_state"] for a in actions]
        env.reset(seed=11)  # another object or shelf, so nothing leaks through
        env.reset(options={"sim_state": saved})
        assert np.array_equal(env.unwrapped.get_sim_state(), saved)
        second = [env.step(a)[0]["environment_state"] for a in actions]
        assert all(np.array_equal(a, b) for a, b in zip(first, second, strict=True))
    finally:
        env.close()


def test_receptacle_sizes_are_in_the_state_and_restore_on_a_fresh_env():
    env = optimus_envs.make("Optimus/ShelfReceptacle-v0", obs_type="state")
    other = optimus_envs.make("Optimus/ShelfReceptacle-v0", obs_type="state")
    try:
        obs, _ = env.reset(seed=3)
        sizes = env.unwrapped.scene_parameters
        assert np.array_equal(obs["environment_state"][-3:], sizes)
        assert env.observation_space["environment_state"].contains(obs["environment_state"])
        restored, _ = other.reset(options={"sim_state": env.unwrapped.get_sim_state()})
        assert np.array_equal(other.unwrapped.scene_parameters, sizes)
        assert np.array_equal(restored["environment_state"], obs["environment_state"])
        top = other.unwrapped.oracle().surface("rung_top")
        assert 2 * top.half_extents[1] == pytest.approx(sizes[1])
        assert 2 * top.half_extents[0] == pytest.approx(sizes[2])
    finally:
        env.close()
        other.close()


def test_training_never_draws_a_held_out_shelf_and_evaluation_draws_only_those():
    task = shelf.ShelfReceptacleTask()
    rng = np.random.default_rng(0)
    held_out = np.array([s.as_array() for s in shelf.HELD_OUT_SIZES])
    low, high = task.scene_parameter_bounds()
    train = np.array([task.sample_scene_parameters(rng, "train") for _ in range(500)])
    assert np.all(train >= low) and np.all(train <= high)
    near = np.all(np.abs(train[:, None, :] - held_out[None]) <= shelf.HELD_OUT_MARGIN, axis=2)
    assert not near.any()
    evaluation = {tuple(task.sample_scene_parameters(rng, "eval")) for _ in range(50)}
    assert evaluation == {tuple(s) for s in held_out}


def test_the_receptacle_split_is_a_kwarg_and_a_reset_option():
    env = optimus_envs.make("Optimus/ShelfReceptacle-v0", obs_type="state")
    held_out = {tuple(s.as_array()) for s in shelf.HELD_OUT_SIZES}
    try:
        env.reset(seed=0, options={"receptacle_split": "eval"})
        assert tuple(env.unwrapped.scene_parameters) in held_out
        env.reset(seed=0)
        assert tuple(env.unwrapped.scene_parameters) not in held_out
        with pytest.raises(optimus_envs.InvalidInputError, match="receptacle_split"):
            env.reset(seed=0, options={"receptacle_split": "test"})
    finally:
        env.close()
    evaluation = optimus_envs.make(
        "Optimus/ShelfReceptacle-v0", obs_type="state", receptacle_split="eval"
    )
    evaluation.reset(seed=5)
    assert tuple(evaluation.unwrapped.scene_parameters) in held_out
    evaluation.close()
    with pytest.raises(optimus_envs.InvalidInputError, match="receptacle_split"):
        optimus_envs.make("Optimus/ShelfReceptacle-v0", receptacle_split="validation")


def test_a_state_with_impossible_shelf_sizes_is_refused():
    env = optimus_envs.make("Optimus/ShelfReceptacle-v0", obs_type="state")
    try:
        env.reset(seed=0)
        state = env.unwrapped.get_sim_state()
        state[-2] = 2.0  # a 2 m wide rung
        with pytest.raises(optimus_envs.InvalidInputError, match="outside"):
            env.reset(options={"sim_state": state})
    finally:
        env.close()


def _stand_on(env: OptimusEnv, rung: str, lift: float = -0.0003) -> None:
    """Put the object upright, at rest, on ``rung``'s centre (``lift`` above it; a hair
    into it by default, so that MuJoCo reports the contact)."""
    surface = next(s for s in env.task.surfaces_for(env.scene_parameters) if s.name == rung)
    address = env.index.object_qpos[0]
    env.data.qpos[address : address + 3] = (*surface.center[:2], surface.top_z + lift)
    env.data.qpos[address + 3 : address + 7] = (1.0, 0.0, 0.0, 0.0)
    env.data.qvel[:] = 0.0
    mujoco.mj_forward(env.model, env.data)


def test_an_object_resting_on_the_middle_rung_succeeds():
    env = optimus_envs.make("Optimus/ShelfPick-1-v0", obs_type="state")
    try:
        env.reset(seed=0)
        base = env.unwrapped
        assert not base.is_success()  # it starts on the bottom rung
        _stand_on(base, "rung_middle")
        assert base.is_success()
        _stand_on(base, "rung_middle", lift=0.02)  # hovering: touches nothing
        assert not base.is_success()
    finally:
        env.close()


def test_an_object_wedged_against_the_rung_above_fails():
    """No part of the object may rest on another rung: here it touches the one above."""
    height = float(optimus_envs.objects.library.load_object("can_00").asset.mesh.extents[2])

    class TightShelf(ShelfSpec):
        """Rungs 0.5 mm closer than the can is tall (no task draws such a shelf)."""

        @property
        def spacing(self) -> float:
            return height - 0.0005 + self.board_thickness

    tight = TightShelf(shelf.SHELF_FRONT_X, 0.0, shelf.SHELF.base_z)
    env = OptimusEnv(shelf.ShelfPickTask("1", shelf=tight), obs_type="state")
    try:
        env.reset(seed=0)
        _stand_on(env, "rung_middle")
        assert env.index.group_rivals("rung_middle").size == 2
        assert not env.is_success()
    finally:
        env.close()


def test_every_drawn_shelf_leaves_the_clearance_its_grasps_were_validated_for():
    from optimus_envs.objects.shelf import SHELF_CLEARANCE, SHELF_DEPTH

    task = shelf.ShelfReceptacleTask()
    rng = np.random.default_rng(1)
    draws = [task.sample_scene_parameters(rng, split) for split in ["train"] * 200 + ["eval"] * 20]
    for sizes in draws:
        spec = task.shelf_for(sizes)
        assert spec.clearance >= SHELF_CLEARANCE - 1e-12, sizes
        assert spec.rung_top_z(2) < spec.base_z + spec.height, sizes  # the top rung fits
        assert spec.depth >= SHELF_DEPTH - 1e-12
    assert shelf.SHELF.clearance >= SHELF_CLEARANCE
