"""Count the parameters of every Optimus policy type and preset, for ``docs/policies.md``.

    uv run python docs/count_parameters.py

Each policy is built on the CPU with Stack's features: two 84x84 cameras (``front``,
``wrist``), ``observation.state`` (9), ``observation.environment_state`` (14) and a 7-D
action. The presets are the paper's nominal sizes; the real count depends on the cameras
and the policy type, so the page quotes this script's table. Nothing is trained.
"""

from __future__ import annotations

from lerobot.configs.types import FeatureType, PolicyFeature

import optimus_policy  # noqa: F401  (registers the policy types)
from optimus_policy.bc_mlp.configuration_bc_mlp import OptimusBCMLPConfig
from optimus_policy.bc_mlp.modeling_bc_mlp import OptimusBCMLPPolicy
from optimus_policy.bc_rnn.configuration_bc_rnn import OptimusBCRNNConfig
from optimus_policy.bc_rnn.modeling_bc_rnn import OptimusBCRNNPolicy
from optimus_policy.bet.configuration_bet import OptimusBeTConfig
from optimus_policy.bet.modeling_bet import OptimusBeTPolicy
from optimus_policy.common.config import PRESETS
from optimus_policy.transformer_gmm.configuration_transformer_gmm import (
    OptimusTransformerGMMConfig,
)
from optimus_policy.transformer_gmm.modeling_transformer_gmm import OptimusTransformerGMMPolicy

POLICIES = {
    "optimus_transformer_gmm": (OptimusTransformerGMMConfig, OptimusTransformerGMMPolicy),
    "optimus_bc_mlp": (OptimusBCMLPConfig, OptimusBCMLPPolicy),
    "optimus_bc_rnn": (OptimusBCRNNConfig, OptimusBCRNNPolicy),
    "optimus_bet": (OptimusBeTConfig, OptimusBeTPolicy),
}
FEATURES = {
    "observation.images.front": PolicyFeature(FeatureType.VISUAL, (3, 84, 84)),
    "observation.images.wrist": PolicyFeature(FeatureType.VISUAL, (3, 84, 84)),
    "observation.state": PolicyFeature(FeatureType.STATE, (9,)),
    "observation.environment_state": PolicyFeature(FeatureType.ENV, (14,)),
}
ACTION = {"action": PolicyFeature(FeatureType.ACTION, (7,))}


def count(kind: str, preset: str) -> tuple[int, int]:
    """All parameters, and those of the camera trunks (ResNet-18s), of one policy."""
    config_class, policy_class = POLICIES[kind]
    config = config_class(
        device="cpu", input_features=dict(FEATURES), output_features=dict(ACTION), preset=preset
    )
    policy = policy_class(config)
    total = sum(p.numel() for p in policy.parameters())
    trunks = sum(p.numel() for name, p in policy.named_parameters() if "trunk" in name)
    return total, trunks


def main() -> None:
    print("| policy type | " + " | ".join(f"`{preset}`" for preset in PRESETS) + " |")
    print("|---|" + "---:|" * len(PRESETS))
    trunks_seen = set()
    for kind in POLICIES:
        cells = []
        for preset in PRESETS:
            total, trunks = count(kind, preset)
            trunks_seen.add(trunks)
            cells.append(f"{total / 1e6:.1f}M ({total:,})")
        print(f"| `{kind}` | " + " | ".join(cells) + " |")
    trunks = max(trunks_seen)
    print(f"\nThe two camera trunks hold {trunks / 1e6:.1f}M ({trunks:,}) of each camera preset.")


if __name__ == "__main__":
    main()
