"""Roll out a policy in an Optimus env and save an mp4 plus a PNG contact sheet.

``optimus-envs-rollout --env Optimus/Stack-v0 --policy scripted --out outputs/rollout``
(also ``optimus quickstart`` at the workspace root). ``--policy scripted`` uses the
oracle-driven pick-and-place in :mod:`optimus_envs.scripted`; ``--policy random`` samples
the action space.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from optimus_envs.episode import Act, EpisodeObserver, run_episode
from optimus_envs.errors import InvalidInputError
from optimus_envs.registration import ENV_IDS, make
from optimus_envs.scripted import scripted_stack_actions
from optimus_envs.video import contact_sheet, write_mp4


@dataclass(frozen=True)
class RolloutSummary:
    env_id: str
    policy: str
    seed: int
    steps: int
    success: bool
    return_: float
    wall_time_s: float
    video: str
    contact_sheet: str


def _actions(env, policy: str, rng: np.random.Generator) -> Iterator[np.ndarray]:
    """The scripted or random policy's actions, one per step."""
    if policy == "scripted":
        yield from scripted_stack_actions(env.unwrapped)
        while True:  # Hold still with the gripper open once the script is done.
            yield np.concatenate([np.zeros(env.action_space.shape[0] - 1), [-1.0]]).astype(
                np.float32
            )
    while True:
        yield rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)


class _Progress(EpisodeObserver):
    """A progress bar over the episode's steps, and each frame's caption."""

    def __init__(self, env_id: str, limit: int | None) -> None:
        self.bar = tqdm(total=limit, desc=env_id, unit="step")
        self.labels = ["t=0"]

    def on_step(self, observation: dict, info: dict) -> None:
        self.bar.update()
        step = len(self.labels)
        self.labels.append(f"t={step}" + (" success" if info["is_success"] else ""))


def record_rollout(
    env: gym.Env,
    act: Act,
    policy: str,
    seed: int,
    out_dir: Path,
    max_steps: int | None = None,
) -> RolloutSummary:
    """Run one episode of ``env`` (made with ``render_mode="rgb_array"``) and save it.

    ``act`` maps each observation to an action (:func:`optimus_envs.episode.run_episode`);
    writes ``rollout.mp4``, ``contact_sheet.png`` and ``summary.json`` to ``out_dir``.
    """
    env_id = env.spec.id if env.spec else type(env.unwrapped).__name__
    start = time.perf_counter()
    progress = _Progress(env_id, max_steps or (env.spec.max_episode_steps if env.spec else None))
    try:
        run = run_episode(
            env, act, seed=seed, max_steps=max_steps, render=True, observers=[progress]
        )
    finally:
        progress.bar.close()
    wall = time.perf_counter() - start
    out_dir.mkdir(parents=True, exist_ok=True)
    video = write_mp4(run.frames, out_dir / "rollout.mp4", fps=env.metadata["render_fps"])
    sheet = contact_sheet(run.frames, out_dir / "contact_sheet.png", labels=progress.labels)
    summary = RolloutSummary(
        env_id,
        policy,
        seed,
        run.steps,
        run.success,
        run.total_reward,
        wall,
        str(video),
        str(sheet),
    )
    (out_dir / "summary.json").write_text(json.dumps(asdict(summary), indent=2))
    return summary


def run_rollout(
    env_id: str = "Optimus/Stack-v0",
    policy: str = "scripted",
    seed: int = 0,
    out_dir: Path = Path("outputs/rollout"),
    max_steps: int | None = None,
) -> RolloutSummary:
    """A scripted or random rollout of ``env_id``, saved by :func:`record_rollout`."""
    if policy not in ("scripted", "random"):
        raise InvalidInputError(f"Unknown policy {policy!r}; choose 'scripted' or 'random'.")
    env = make(env_id, obs_type="state", render_mode="rgb_array")
    try:
        actions = _actions(env, policy, np.random.default_rng(seed))
        return record_rollout(
            env, lambda observation: next(actions), policy, seed, out_dir, max_steps
        )
    finally:
        env.close()


def format_summary(summary: RolloutSummary) -> str:
    rows = [
        ("env", summary.env_id),
        ("policy", summary.policy),
        ("seed", str(summary.seed)),
        ("steps", str(summary.steps)),
        ("success", "yes" if summary.success else "no"),
        ("return", f"{summary.return_:.1f}"),
        ("wall time", f"{summary.wall_time_s:.1f} s"),
        ("video", summary.video),
        ("contact sheet", summary.contact_sheet),
    ]
    width = max(len(k) for k, _ in rows)
    lines = [f"| {'item'.ljust(width)} | value |", f"|{'-' * (width + 2)}|-------|"]
    lines += [f"| {k.ljust(width)} | {v} |" for k, v in rows]
    return "\n".join(lines)


def build_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    parser = parser or argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="Optimus/Stack-v0", choices=ENV_IDS, metavar="ID")
    # "tamp" needs optimus-tamp; the workspace's `optimus rollout` provides it.
    parser.add_argument("--policy", default="scripted", choices=("scripted", "random", "tamp"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("outputs/rollout"))
    parser.add_argument("--max-steps", type=int, default=None)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.policy == "tamp":
        raise SystemExit("--policy tamp needs optimus-tamp: run `optimus rollout --policy tamp`.")
    summary = run_rollout(args.env, args.policy, args.seed, args.out, args.max_steps)
    print(format_summary(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
