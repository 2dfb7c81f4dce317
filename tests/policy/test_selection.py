"""Checkpoint selection (``optimus-select``, and ``select(SelectConfig)`` as a library call):
a run's checkpoints scored on validation problems that evaluation then leaves out, end to
end on a tiny TAMP dataset (the ``tamp_dataset`` and ``trained_run`` fixtures of conftest)."""

import json
from pathlib import Path

import pytest

from optimus_policy.checkpoints import SELECTION_RECORD
from optimus_policy.cli import evaluate as eval_cli
from optimus_policy.cli.select import main as select_main
from optimus_policy.errors import ConfigError
from optimus_policy.evaluation.problems import validation_problems
from optimus_policy.selection import (
    Candidate,
    CandidateScore,
    SelectConfig,
    SelectResult,
    best,
    candidates,
    select,
)


def _score(step: int, weights: str, success: float) -> CandidateScore:
    candidate = Candidate(Path(f"run/checkpoints/{step:06d}"), step, weights, has_ema=True)
    return CandidateScore(candidate, success, [success], [7], {})


def test_the_best_candidate_wins_and_ties_go_to_the_later_step_then_the_ema():
    assert best([_score(1, "ema", 0.5), _score(2, "training", 0.9)]).candidate.step == 2
    assert best([_score(1, "ema", 0.9), _score(2, "training", 0.5)]).candidate.step == 1
    tied = best([_score(1, "ema", 0.5), _score(2, "training", 0.5), _score(2, "ema", 0.5)])
    assert (tied.candidate.step, tied.candidate.weights) == (2, "ema")
    with pytest.raises(ValueError, match="No candidates"):
        best([])


def test_problems_after_a_skip_are_disjoint_from_the_first(tamp_dataset):
    (first,) = validation_problems(tamp_dataset, 1)
    (second,) = validation_problems(tamp_dataset, 1, skip=1)
    assert first.episode_index != second.episode_index
    with pytest.raises(ValueError, match=r"after the first 1.*--skip"):
        validation_problems(tamp_dataset, 2, skip=1)


def test_a_run_with_an_ema_offers_both_weights_of_every_checkpoint(trained_run):
    found = [(c.step, c.weights) for c in candidates(trained_run)]
    assert found == [(1, "ema"), (1, "training"), (2, "ema"), (2, "training")]
    assert [(c.step, c.weights) for c in candidates(trained_run, from_step=2, weights="ema")] == [
        (2, "ema")
    ]
    with pytest.raises(ValueError, match="no checkpoints at or after step 3"):
        candidates(trained_run, from_step=3)


def test_select_then_evaluate_on_the_problems_left_out(
    tamp_dataset, trained_run, tmp_path, user_error
):
    source_config = (
        trained_run / "checkpoints" / "000002" / "pretrained_model" / "config.json"
    ).read_text()
    common = ["--run", str(trained_run), "--dataset", str(tamp_dataset), "--episodes", "1"]
    assert select_main([*common, "--skip", "1", "--from-step", "2"]) == 0

    report = json.loads((trained_run / "selection" / "selection.json").read_text())
    assert [(s["step"], s["weights"]) for s in report["scores"]] == [(2, "ema"), (2, "training")]
    (selection_episode,) = {e for s in report["scores"] for e in s["episode_indices"]}
    assert (trained_run / "selection" / "selection.md").is_file()
    assert (trained_run / "selection" / "selection.png").is_file()

    selected = trained_run / "selected" / "pretrained_model"
    record = json.loads((selected / SELECTION_RECORD).read_text())
    assert record["selection_episodes"] == [selection_episode] and record["candidates"] == 2
    chosen = max(
        report["scores"], key=lambda s: (s["success_mean"], s["step"], s["weights"] == "ema")
    )
    assert (record["step"], record["weights"]) == (chosen["step"], chosen["weights"])
    config = json.loads((selected / "config.json").read_text())
    assert config["act_with_ema"] is (record["weights"] == "ema")
    # The selected copy's config is its own: the run's checkpoint is left as it was.
    assert (
        trained_run / "checkpoints" / "000002" / "pretrained_model" / "config.json"
    ).read_text() == source_config

    out = tmp_path / "eval"
    argv = ["--policy", str(trained_run / "selected"), "--dataset", str(tamp_dataset)]
    assert eval_cli.main([*argv, "--episodes", "1", "--seeds", "1", "--out", str(out)]) == 0
    evaluation = json.loads((out / "eval.json").read_text())
    assert evaluation["episode_results"][0]["episode"] != selection_episode
    assert evaluation["selected_from"]["step"] == record["step"]
    assert f"selected at step {record['step']}" in evaluation["summaries"][0]["name"]
    with user_error(f"selected on validation episodes \\[{selection_episode}\\]"):
        eval_cli.main([*argv, "--episodes", "1", "--skip", "1", "--out", str(tmp_path / "biased")])


def test_a_selection_resumes_from_its_saved_scores(tamp_dataset, trained_run, tmp_path):
    """A saved score is reused while what it depends on is unchanged: marked by hand, the
    mark comes back; with another seed the candidate is rolled out again. Through the
    library call, whose result says what it chose and wrote."""
    config = SelectConfig(
        run=trained_run,
        dataset=tamp_dataset,
        episodes=1,
        skip=1,
        from_step=2,
        weights="ema",
        out=tmp_path / "selected",
    )
    result = select(config)
    assert isinstance(result, SelectResult) and len(result.scores) == 1
    assert (result.chosen.candidate.step, result.chosen.candidate.weights) == (2, "ema")
    assert result.selected == tmp_path / "selected" / "pretrained_model"
    assert (result.selected / SELECTION_RECORD).is_file()
    assert (result.report_dir / "selection.md").read_text() == result.table + "\n"
    saved = result.report_dir / "candidates" / "000002_ema.json"
    record = json.loads(saved.read_text())
    record["score"]["success_mean"] = 0.125  # no rollout of this policy gives 1/8 on 1 problem
    saved.write_text(json.dumps(record))

    assert select(config).chosen.success_mean == 0.125
    again = select(SelectConfig(**{**vars(config), "seed": 3}))  # another seed: new rollouts
    assert again.chosen.success_mean != 0.125


@pytest.mark.parametrize(
    ("fields", "match"),
    [
        ({"workers": 0}, "--workers and --seeds must be at least 1"),
        ({"weights": "average"}, "weights must be 'both', 'ema' or 'training'"),
        ({"skip": -1}, "skip >= 0"),
    ],
)
def test_a_select_config_that_cannot_work_is_refused_naming_the_fix(fields, match):
    with pytest.raises(ConfigError, match=match):
        SelectConfig(run="run", dataset="data", **fields)


def test_selection_fails_before_rolling_out_when_the_problems_are_too_few(
    tamp_dataset, trained_run, user_error
):
    common = ["--run", str(trained_run), "--dataset", str(tamp_dataset)]
    with user_error("fewer than the 2 requested after the first 1"):
        select_main([*common, "--episodes", "2", "--skip", "1"])
