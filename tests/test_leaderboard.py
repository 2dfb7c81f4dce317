"""benchmarks/leaderboard.py: the committed results read back, labelled and kept apart."""

import importlib.util
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
BENCHMARKS = ROOT / "benchmarks"
# The current reports, and the experiments' run folders the leaderboard reads beside them.
ROOTS = (BENCHMARKS / "results", ROOT / "docs" / "experiments" / "runs")
_spec = importlib.util.spec_from_file_location("leaderboard", BENCHMARKS / "leaderboard.py")
leaderboard = importlib.util.module_from_spec(_spec)
sys.modules["leaderboard"] = leaderboard  # dataclasses look their module up there
_spec.loader.exec_module(leaderboard)

PAPER_TRAINING = {
    "steps": 40000,
    "batch_size": 16,
    "lr": 1e-4,
    "scheduler": {"decay_steps": 100000},
    "gmm_min_std": 1e-4,
    "ema_decay": None,
    "seed": 1000,
}


def report(demos: int, summaries: list[dict], training: dict) -> dict:
    return {
        "demos": demos,
        "action_noise": 0.1,
        "action_noise_rotation": 0.02,
        "preset": "lowdim",
        "episodes": 50,
        "seeds": 3,
        "training": training,
        "summaries": summaries,
    }


def summary(name: str, per_seed: list[float]) -> dict:
    mean = sum(per_seed) / len(per_seed)
    return {
        "name": name,
        "success_mean": mean,
        "success_ci95": [mean, mean],
        "success_per_seed": per_seed,
    }


def test_every_committed_report_is_read_with_its_own_success_rates():
    """Each report's every row is on the leaderboard: from that report, or, where another
    report carries the same run's same evaluation, from one of the two."""
    conditions = leaderboard.collect(*ROOTS)
    entries = [e for rows in conditions.values() for e in rows]
    assert {e.source.split("/")[0] for e in entries} == {"benchmarks", "docs"}
    kept = {leaderboard.repeat_key(e) for e in entries}
    paths = leaderboard.report_paths(*ROOTS)
    assert len(paths) > 1 and paths[0] == BENCHMARKS / "results" / "policy_success.json"
    for path in paths:
        source = str(path.with_suffix(".md").relative_to(ROOT))
        report = json.loads(path.read_text())
        read = leaderboard.entries_of(report, source)
        assert len(read) == len(report["summaries"]), path
        for entry, s in zip(read, report["summaries"], strict=True):
            assert entry.success_per_seed == s["success_per_seed"], (path, s["name"])
            assert entry.success_mean == s["success_mean"], (path, s["name"])
            assert leaderboard.repeat_key(entry) in kept, (path, s["name"])


def test_recipes_are_labelled_by_how_they_differ_from_the_paper():
    ema = PAPER_TRAINING | {"ema_decay": 0.9999}
    assert leaderboard.recipe_label("optimus_transformer_gmm", PAPER_TRAINING, []) == "paper"
    assert leaderboard.recipe_label("optimus_bet", PAPER_TRAINING | {"gmm_min_std": None}, []) == (
        "paper"
    )
    floor = ema | {"gmm_min_std": 0.01, "seed": 1}
    assert leaderboard.recipe_label("optimus_transformer_gmm", floor, ["all steps"]) == (
        "GMM floor 0.01, loss on all steps, training seed 1 + EMA 0.9999"
    )
    bf16 = floor | {"batch_size": 64, "dtype": "bfloat16"}
    assert leaderboard.recipe_label("optimus_transformer_gmm", bf16, []) == (
        "GMM floor 0.01, batch 64, bf16, training seed 1 + EMA 0.9999"
    )
    assert leaderboard.recipe_label("optimus_transformer_gmm", ema | {"dtype": "float32"}, []) == (
        "paper + EMA 0.9999"
    )
    assert leaderboard.acting_label(["no EMA", "gripper vote"]) == "training weights, gripper vote"
    assert leaderboard.acting_label(["EMA 0.9999"]) == "EMA"
    # optimus-select's picks share one series, whichever step and weights each run picked.
    picks = [["no EMA", "selected at step 35000"], ["EMA 0.9999", "selected at step 20000"]]
    assert {leaderboard.acting_label(q) for q in picks} == {"checkpoint selected on other problems"}


def test_reports_on_other_data_get_their_own_table_and_repeats_are_dropped(tmp_path):
    gmm = {"optimus_transformer_gmm": PAPER_TRAINING}
    rows = [
        summary("optimus_transformer_gmm (lowdim)", [0.8, 0.9, 1.0]),
        summary("TAMP expert", [1.0] * 3),
    ]
    for name, demos in (("a", 1000), ("b", 1000), ("c", 300)):
        (tmp_path / name).mkdir()
        (tmp_path / name / "policy_success.json").write_text(json.dumps(report(demos, rows, gmm)))

    conditions = leaderboard.collect(tmp_path)
    assert sorted(c.demos for c in conditions) == [300, 1000]
    for entries in conditions.values():
        assert [e.method for e in entries] == ["optimus_transformer_gmm", "TAMP expert"]
    best = leaderboard.headline(next(iter(conditions.values())))
    assert best[0].steps == 40000 and best[0].success_mean == pytest.approx(0.9)


def test_a_report_on_the_tcp_relative_state_gets_its_own_table(tmp_path):
    gmm = {"optimus_transformer_gmm": PAPER_TRAINING}
    rows = [summary("optimus_transformer_gmm (lowdim)", [0.8, 0.9, 1.0])]
    for name, relative in (("poses", None), ("relative", True)):
        (tmp_path / name).mkdir()
        contents = report(1000, rows, gmm)
        if relative is not None:  # reports from before the option have no such key
            contents["tcp_relative_state"] = relative
        (tmp_path / name / "policy_success.json").write_text(json.dumps(contents))
    conditions = leaderboard.collect(tmp_path)
    assert sorted(c.tcp_relative_state for c in conditions) == [False, True]
    titles = [c.title() for c in conditions]
    assert sum("relative to the TCP" in t for t in titles) == 1


def test_an_unreadable_agent_name_or_a_missing_training_record_fails_loudly(tmp_path):
    (tmp_path / "policy_success.json").write_text(
        json.dumps(report(1000, [summary("a policy of mine", [1.0])], {}))
    )
    with pytest.raises(ValueError, match="cannot read the agent name 'a policy of mine'"):
        leaderboard.collect(tmp_path)
    (tmp_path / "policy_success.json").write_text(
        json.dumps(report(1000, [summary("optimus_bet (lowdim)", [1.0])], {}))
    )
    with pytest.raises(ValueError, match="no training record 'optimus_bet'"):
        leaderboard.collect(tmp_path)
    with pytest.raises(FileNotFoundError, match=r"run benchmarks/policy_success\.py first"):
        leaderboard.collect(tmp_path / "empty")


def test_runs_of_one_recipe_with_other_training_seeds_are_set_side_by_side(tmp_path):
    name = "optimus_transformer_gmm (lowdim)"
    trainings = {
        "default": (PAPER_TRAINING, [0.8, 0.8, 0.8]),
        "seed1": (PAPER_TRAINING | {"seed": 1}, [1.0, 0.9, 1.0]),
        "floor": (PAPER_TRAINING | {"gmm_min_std": 0.01}, [0.5, 0.5, 0.5]),  # one seed only
    }
    for directory, (training, per_seed) in trainings.items():
        (tmp_path / directory).mkdir()
        body = report(1000, [summary(name, per_seed)], {"optimus_transformer_gmm": training})
        (tmp_path / directory / "policy_success.json").write_text(json.dumps(body))

    entries = next(iter(leaderboard.collect(tmp_path).values()))
    assert {e.recipe for e in entries} == {"paper", "training seed 1", "GMM floor 0.01"}
    (runs,) = leaderboard.across_training_seeds(entries)
    assert (runs.recipe, runs.acting, runs.steps, runs.seeds) == (
        "paper",
        "training weights",
        40000,
        [1000, 1],
    )
    assert runs.mean == pytest.approx((0.8 + 29 / 30) / 2)
    assert leaderboard.training_runs_table([runs])[-1].endswith("| 88.3% | 1000: 80.0%, 1: 96.7% |")


def test_a_repeat_that_names_its_failures_replaces_one_that_does_not(tmp_path):
    gmm = {"optimus_transformer_gmm": PAPER_TRAINING}
    name = "optimus_transformer_gmm (lowdim)"
    older = summary(name, [0.8, 0.8, 0.8])
    newer = older | {"failures": {"cube_1 fell off cube_0": 20, "never grasped cube_1": 10}}
    for directory, row in (("a_older", older), ("b_newer", newer)):
        (tmp_path / directory).mkdir()
        body = report(1000, [row], gmm)
        (tmp_path / directory / "policy_success.json").write_text(json.dumps(body))

    (entry,) = next(iter(leaderboard.collect(tmp_path).values()))
    assert entry.source == "b_newer/policy_success.md"
    assert entry.main_failure() == "cube_1 fell off cube_0 (20 of 30)"
    assert "| cube_1 fell off cube_0 (20 of 30) |" in leaderboard.markdown_table([entry])[-1]
    old = leaderboard.entries_of(report(1000, [older], gmm), "a_older/policy_success.md")
    assert old[0].main_failure() == "not recorded"
    perfect = report(1000, [summary(name, [1.0] * 3) | {"failures": {}}], gmm)
    assert leaderboard.entries_of(perfect, "p.md")[0].main_failure() == "none"


def test_a_run_carried_by_a_later_report_keeps_its_own_report_as_source(tmp_path):
    """A report that trains a new run beside an old one carries the old run's saved
    evaluation; the leaderboard cites the old run's own report for it."""
    name = "optimus_transformer_gmm (lowdim)"
    row = summary(name, [0.9, 0.9, 0.9]) | {"failures": {"still holding cube_1": 15}}
    own = report(1000, [row], {"optimus_transformer_gmm": PAPER_TRAINING})
    all_steps = summary("optimus_transformer_gmm (lowdim, all steps)", [0.8] * 3) | {"failures": {}}
    carrier = report(
        1000,
        [row, all_steps],
        {
            "optimus_transformer_gmm": PAPER_TRAINING,
            "optimus_transformer_gmm (all steps)": PAPER_TRAINING,
        },
    )
    # The carrier sorts first, so it is read first.
    for directory, body in (("a_carrier", carrier), ("b_own", own)):
        (tmp_path / directory).mkdir()
        (tmp_path / directory / "policy_success.json").write_text(json.dumps(body))

    entries = next(iter(leaderboard.collect(tmp_path).values()))
    assert len(entries) == 2
    sources = {entry.recipe: entry.source for entry in entries}
    assert sources[leaderboard.entries_of(own, "x")[0].recipe] == "b_own/policy_success.md"
    assert "a_carrier/policy_success.md" in sources.values()


def test_each_condition_shows_how_clean_its_own_demos_are(tmp_path):
    gmm = {"optimus_transformer_gmm": PAPER_TRAINING}
    rows = [summary("optimus_transformer_gmm (lowdim)", [0.8, 0.9, 1.0])]
    for name, noise in (("noisy", 0.1), ("clean", 0.05)):
        (tmp_path / name).mkdir()
        contents = report(1000, rows, gmm) | {"action_noise": noise, "dataset": f"/d/{name}_data"}
        (tmp_path / name / "policy_success.json").write_text(json.dumps(contents))
    measured = {
        "root": "/elsewhere/noisy_data",
        "episodes": 1000,
        "replanned": 203,
        "extra_gripper_changes": 58,
        "executed_deviation_translation": 0.1,
        "executed_deviation_rotation": 0.02,
    }
    datasets = leaderboard.datasets_by_condition(tmp_path)
    by_noise = {c.action_noise: names for c, names in datasets.items()}
    assert by_noise == {0.1: {"noisy_data"}, 0.05: {"clean_data"}}
    # No demo_quality.json yet: nothing to say.
    assert leaderboard.demo_quality_lines(tmp_path, by_noise[0.1]) == []
    (tmp_path / "demo_quality.json").write_text(json.dumps([measured]))
    line = leaderboard.demo_quality_lines(tmp_path, by_noise[0.1])[0]
    assert "203 of 1000 replanned, 58 with more gripper changes" in line
    assert "noise measured 0.100 (rotations 0.020)" in line
    assert leaderboard.demo_quality_lines(tmp_path, by_noise[0.05]) == []
