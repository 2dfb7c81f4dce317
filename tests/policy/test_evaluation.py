"""Evaluation end to end, as ``optimus eval``/``optimus-eval`` and as the library call
``evaluate(EvalConfig)``: a tiny TAMP dataset, a briefly trained policy, held-out problems
(the ``tamp_dataset`` and ``trained_run`` fixtures of conftest)."""

import json

import numpy as np
import pytest
import torch

from optimus_cli.main import main as optimus_main
from optimus_policy.cli.evaluate import main as eval_main
from optimus_policy.episodes import EpisodeResult
from optimus_policy.errors import ConfigError
from optimus_policy.evaluation import EvalConfig, EvalResult, evaluate
from optimus_policy.evaluation.problems import dataset_env_kwargs, validation_problems
from optimus_policy.evaluation.threads import rollout_threads, rollout_threads_for


def test_validation_problems_restore_their_episodes(tamp_dataset):
    env_id, kwargs = dataset_env_kwargs(tamp_dataset)
    assert env_id == "Optimus/Stack-v0" and kwargs["obs_type"] == "state"
    (problem,) = validation_problems(tamp_dataset, 1)
    assert problem.sim_state.dtype == np.float64 and problem.seed is not None
    with pytest.raises(ValueError, match="fewer than"):
        validation_problems(tamp_dataset, 5)


def test_train_then_evaluate_with_the_expert(tamp_dataset, trained_run, tmp_path):
    """``optimus eval --expert``: the root CLI brings the TAMP expert as a baseline."""
    run = trained_run
    out = tmp_path / "eval"
    assert (
        optimus_main(
            [
                "eval",
                "--policy",
                str(run),
                "--dataset",
                str(tamp_dataset),
                "--episodes",
                "1",
                "--seeds",
                "2",
                "--expert",
                "--videos",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    report = json.loads((out / "eval.json").read_text())
    policy, expert = report["summaries"]
    assert policy["seeds"] == [0, 1] and len(policy["success_per_seed"]) == 2
    assert policy["latency_median_ms"] > 0
    assert expert["name"] == "TAMP expert" and expert["success_mean"] == 1.0
    assert len(report["episode_results"]) == 2
    # Two training steps do not stack blocks: each failure is named, and counted.
    failed = [r for r in report["episode_results"] if not r["success"]]
    assert all(r["failure"] for r in failed)
    assert sum(policy["failures"].values()) == len(failed)
    assert expert["failures"] == {}
    # The expert closes on cube_1 and lets go over cube_0 (twice more for each re-grasp).
    assert expert["gripper_changes_mean"] >= 2
    # The summary's mean is the mean of the counts each episode record carries.
    counts = [r["gripper_changes"] for r in report["episode_results"]]
    assert policy["gripper_changes_mean"] == pytest.approx(np.mean(counts))
    # The expert opens over the base only; re-grasps open fingers that pinch nothing.
    assert expert["opens_away_from_support_mean"] == 0.0
    opens = [r["opens_away_from_support"] for r in report["episode_results"]]
    assert policy["opens_away_from_support_mean"] == pytest.approx(np.mean(opens))
    assert report["videos"] and all(path.endswith(".mp4") for path in report["videos"])
    assert report["gripper_vote"] is False and report["most_likely_mode"] is False
    assert report["torch_threads"] == rollout_threads_for("cpu", has_cameras=False)


def test_evaluate_is_a_library_call_with_a_typed_result(tamp_dataset, trained_run, tmp_path):
    config = EvalConfig(
        dataset=tamp_dataset,
        policy=trained_run,
        episodes=1,
        seeds=1,
        gripper_vote=True,
        most_likely_mode=True,
        out=tmp_path / "eval_vote",
    )
    result = evaluate(config)
    assert isinstance(result, EvalResult) and result.env_id == "Optimus/Stack-v0"
    (summary,) = result.summaries
    name = "optimus_transformer_gmm (lowdim, gripper vote, most likely mode, EMA 0.9)"
    assert summary.name == name and summary.seeds == [0]
    policy = result.policy
    assert policy.gripper_vote and policy.most_likely_mode and policy.ema_decay == 0.9
    assert policy.checkpoint == trained_run / "checkpoints" / "last" / "pretrained_model"
    (episode,) = policy.episodes
    assert isinstance(episode, EpisodeResult) and episode.episode_index == result.problems[0]
    assert len(episode.action_latencies_s) == episode.steps and not episode.frames
    assert episode.success or episode.failure
    report = result.as_json()
    assert report["summaries"][0]["name"] == name and report["table"] == result.table
    assert report["episode_results"][0]["gripper_changes"] == episode.gripper_changes
    assert not config.out.exists()  # no videos asked for: evaluate writes nothing
    result.write(config.out / "eval.json")
    assert json.loads((config.out / "eval.json").read_text()) == json.loads(json.dumps(report))


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("workers", 0, "--workers must be at least 1, got 0"),
        ("seeds", 0, "--seeds must be at least 1"),
        ("episodes", 0, "pass --episodes 1 or more"),
        ("cpu_encoder_dtype", "float16", "float32 or bfloat16, got 'float16'"),
    ],
)
def test_an_eval_config_that_cannot_work_is_refused_naming_the_fix(field, value, match):
    with pytest.raises(ConfigError, match=match):
        EvalConfig(dataset="data", policy="run", **{field: value})


def test_nothing_to_evaluate_and_the_expert_without_the_planner_are_refused(tamp_dataset):
    with pytest.raises(ConfigError, match="Nothing to evaluate"):
        evaluate(EvalConfig(dataset=tamp_dataset))
    # optimus-policy's own command has no planner: its --expert points to optimus eval.
    with pytest.raises(SystemExit, match="optimus eval --expert"):
        eval_main(["--dataset", str(tamp_dataset), "--expert"])


def test_worker_processes_give_the_same_results(tamp_dataset, trained_run, tmp_path, user_error):
    """The policy only: the expert runs through the same run_jobs, and each pool of
    spawned workers costs tens of seconds of imports in the suite."""
    common = ["--policy", str(trained_run), "--dataset", str(tamp_dataset), "--episodes", "1"]
    reports = {}
    for workers in (1, 2):
        out = tmp_path / f"workers{workers}"
        argv = [*common, "--seeds", "2", "--workers", str(workers), "--out", str(out)]
        assert eval_main(argv) == 0
        reports[workers] = json.loads((out / "eval.json").read_text())
    one, two = reports[1], reports[2]
    assert one["workers"] == 1 and two["workers"] == 2
    assert two["episode_results"] == one["episode_results"]
    for single, spread in zip(one["summaries"], two["summaries"], strict=True):
        assert spread["success_per_seed"] == single["success_per_seed"]
        assert spread["failures"] == single["failures"]
    with user_error("--workers must be at least 1"):
        eval_main([*common, "--workers", "0", "--out", str(tmp_path / "none")])


def test_the_interval_over_seeds_needs_two_seeds():
    from optimus_policy.evaluation.report import markdown, summarise

    def results(seeds, successes):
        return [
            EpisodeResult(i, seed, ok, 100, [0.001])
            for seed, row in zip(seeds, successes, strict=True)
            for i, ok in enumerate(row)
        ]

    single = summarise("one", results([0], [[True, False]]))
    assert single.success_mean == 0.5 and single.success_ci95 is None
    assert "n/a (one seed)" in markdown([single])
    rows = [[i < hits for i in range(10)] for hits in (6, 7, 8)]
    three = summarise("three", results([0, 1, 2], rows))
    # mean 0.7, sample std 0.1, t(0.975, 2) = 4.303: 0.7 -+ 4.303 * 0.1 / sqrt(3)
    assert three.success_mean == pytest.approx(0.7)
    assert three.success_ci95 == pytest.approx((0.4516, 0.9484), abs=1e-4)


def test_the_gripper_counts_of_the_episodes_are_averaged():
    """Each episode counts its changes with optimus_envs.episode.GripperChanges."""
    from optimus_policy.evaluation.report import summarise

    results = [EpisodeResult(0, 0, True, 9, gripper_changes=n) for n in (2, 4, 9)]
    assert summarise("policy", results).gripper_changes_mean == 5.0
    results = [EpisodeResult(0, 0, False, 9, opens_away_from_support=n) for n in (0, 3)]
    assert summarise("policy", results).opens_away_from_support_mean == 1.5


def test_failures_are_counted_by_reason_most_frequent_first():
    from optimus_policy.evaluation.report import markdown, summarise

    reasons = [None, "dropped cube_1", "never grasped cube_1", "never grasped cube_1"]
    results = [
        EpisodeResult(i, 0, reason is None, 50, [0.001], failure=reason)
        for i, reason in enumerate(reasons)
    ]
    summary = summarise("policy", results)
    assert list(summary.failures.items()) == [("never grasped cube_1", 2), ("dropped cube_1", 1)]
    assert "| policy | never grasped cube_1 | 2 |" in markdown([summary])
    assert "by reason" not in markdown([summarise("perfect", results[:1])])


def test_a_checkpoint_that_does_not_fit_the_env_fails_before_rolling_out():
    import gymnasium as gym
    from lerobot.configs.types import FeatureType, PolicyFeature

    from optimus_policy.evaluation.compatibility import check_policy_fits_env

    env = gym.make("Optimus/Stack-v0", obs_type="state")
    space = env.observation_space
    env.close()
    fits = {
        "observation.state": PolicyFeature(type=FeatureType.STATE, shape=(9,)),
        "observation.environment_state": PolicyFeature(type=FeatureType.ENV, shape=(14,)),
    }
    check_policy_fits_env(fits, space, "Optimus/Stack-v0")
    # A policy trained on a three-block task: 7 numbers per block.
    three = dict(fits, **{"observation.environment_state": PolicyFeature(FeatureType.ENV, (21,))})
    with pytest.raises(ValueError, match=r"shape \(21,\) in the checkpoint but \(14,\)"):
        check_policy_fits_env(three, space, "Optimus/Stack-v0")
    wrist = dict(
        fits, **{"observation.images.wrist": PolicyFeature(FeatureType.VISUAL, (3, 84, 84))}
    )
    with pytest.raises(ValueError, match=r"observation\.images\.wrist is not observed"):
        check_policy_fits_env(wrist, space, "Optimus/Stack-v0")


@pytest.fixture
def two_torch_threads():
    """Two intra-op threads for the test, so that a rule answering 1 cannot pass by chance."""
    previous = torch.get_num_threads()
    torch.set_num_threads(2)
    yield 2
    torch.set_num_threads(previous)


def test_policies_without_cameras_roll_out_on_one_cpu_thread(monkeypatch, two_torch_threads):
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    with rollout_threads("cpu", has_cameras=False) as threads:
        assert threads == 1 and torch.get_num_threads() == 1
    assert torch.get_num_threads() == two_torch_threads
    assert rollout_threads_for("cpu", has_cameras=True) == two_torch_threads
    assert rollout_threads_for("cuda", has_cameras=False) == two_torch_threads


def test_a_set_omp_num_threads_is_kept(monkeypatch, two_torch_threads):
    monkeypatch.setenv("OMP_NUM_THREADS", "2")
    assert rollout_threads_for("cpu", has_cameras=False) == two_torch_threads
