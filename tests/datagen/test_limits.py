"""Data generation stops with an explanation when too few demos can be made."""

import pytest

from optimus_tamp.datagen.config import DatagenConfig
from optimus_tamp.datagen.generate import generate


def test_too_few_successes_fail_with_the_reasons(tmp_path):
    # A planning budget far too small for any plan: every episode fails.
    config = DatagenConfig(
        env_id="Optimus/Stack-v0",
        num_demos=2,
        out=tmp_path / "d",
        plan_budget_s=1e-6,
        max_episodes=2,
        plan_shard_size=1,
    )
    with pytest.raises(RuntimeError, match="timeout"):
        generate(config)
    assert not (tmp_path / "d").exists()
