"""Record a TAMP expert episode as video: ``optimus rollout --policy tamp``."""

from __future__ import annotations

from pathlib import Path

from optimus_envs import make
from optimus_envs.rollout import RolloutSummary, record_rollout
from optimus_tamp.execution.expert import TampExpert


def expert_rollout(
    env_id: str, seed: int, out_dir: Path, max_steps: int | None = None
) -> RolloutSummary:
    expert = TampExpert(make(env_id, obs_type="state", render_mode="rgb_array"))
    try:
        return record_rollout(
            expert, lambda observation: expert.expert_action(), "tamp", seed, out_dir, max_steps
        )
    finally:
        expert.close()
