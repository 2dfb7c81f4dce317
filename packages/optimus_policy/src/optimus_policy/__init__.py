"""Optimus policies for LeRobot: the OPTIMUS Transformer-GMM and its baselines.

Importing this package registers the policy types with LeRobot (``lerobot-train
--policy.discover_packages_path=optimus_policy --policy.type=optimus_transformer_gmm``)
the ``optimus_linear_decay`` scheduler and the fused ``optimus_adamw`` optimiser:

- ``optimus_transformer_gmm``: the paper's model (:mod:`optimus_policy.transformer_gmm`);
- ``optimus_bc_mlp``, ``optimus_bc_rnn``, ``optimus_bet``: the baselines.
"""

from optimus_policy.bc_mlp.configuration_bc_mlp import OptimusBCMLPConfig
from optimus_policy.bc_rnn.configuration_bc_rnn import OptimusBCRNNConfig
from optimus_policy.bet.configuration_bet import OptimusBeTConfig
from optimus_policy.transformer_gmm.configuration_transformer_gmm import (
    OptimusTransformerGMMConfig,
)

POLICY_TYPES = ("optimus_transformer_gmm", "optimus_bc_mlp", "optimus_bc_rnn", "optimus_bet")

__all__ = [
    "POLICY_TYPES",
    "OptimusBCMLPConfig",
    "OptimusBCRNNConfig",
    "OptimusBeTConfig",
    "OptimusTransformerGMMConfig",
]
