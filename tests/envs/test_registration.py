import gymnasium as gym
import pytest

import optimus_envs
from optimus_envs.registration import EPISODE_LIMIT_FACTOR, REGISTRATIONS


def test_all_paper_stack_ids_are_registered():
    expected = {
        "Optimus/Stack-v0",
        "Optimus/StackThree-v0",
        "Optimus/StackFour-v0",
        "Optimus/StackFive-v0",
        "Optimus/StackAdapt-v0",
    }
    assert expected <= set(optimus_envs.ENV_IDS)
    for env_id in expected:
        assert env_id in gym.registry


def test_episode_limits_grow_with_task_length():
    limits = {r.name: r.max_episode_steps for r in REGISTRATIONS}
    assert limits["Stack"] < limits["StackThree"] < limits["StackFour"] < limits["StackFive"]
    assert gym.spec("Optimus/Stack-v0").max_episode_steps == limits["Stack"]


def test_episode_limits_leave_room_for_a_retry():
    # Stack's longest expert demo is 119 steps: 3x that, rounded up to 10.
    assert gym.spec("Optimus/Stack-v0").max_episode_steps == 360
    for registration in REGISTRATIONS:
        limit = gym.spec(registration.env_id).max_episode_steps
        assert limit == registration.max_episode_steps
        longest = registration.longest_demo_steps
        assert EPISODE_LIMIT_FACTOR * longest <= limit < EPISODE_LIMIT_FACTOR * longest + 10


def test_unknown_id_lists_every_valid_id():
    with pytest.raises(optimus_envs.UnknownEnvIdError) as error:
        optimus_envs.make("Optimus/Stak-v0")
    for env_id in optimus_envs.ENV_IDS:
        assert env_id in str(error.value)


def test_unknown_id_through_gymnasium_also_fails():
    with pytest.raises(gym.error.NameNotFound):
        gym.make("Optimus/Stak-v0")


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"obs_type": "rgb"}, "obs_type"),
        ({"control_mode": "osc"}, "control_mode"),
        ({"camera_names": ["front", "ceiling"]}, "ceiling"),
        ({"render_mode": "rgbd_tuple"}, "render_mode"),
        ({"image_size": 0}, "image_size"),
    ],
)
@pytest.mark.filterwarnings("ignore:.*render_mode:UserWarning")
def test_bad_constructor_arguments_fail_early(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gym.make("Optimus/Stack-v0", **kwargs)


def test_shelf_tasks_recommend_a_longer_planning_budget():
    assert optimus_envs.recommended_plan_budget("Optimus/Stack-v0") is None
    for env_id in optimus_envs.ENV_IDS:
        if "/Shelf" in env_id:
            assert optimus_envs.recommended_plan_budget(env_id) == 15.0
    assert optimus_envs.recommended_plan_budget("Optimus/Nope-v0") is None
