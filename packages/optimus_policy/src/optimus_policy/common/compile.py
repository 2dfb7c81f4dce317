"""Opt-in compiled rollouts: ``torch.compile`` with Inductor's weight freezing.

Freezing folds the (constant, at evaluation) weights into the compiled graph and packs
them for oneDNN, which is what made compiling pay off at batch size one on a CPU. The
packed plans (common/packed_trunk, common/packed_gpt) now do the same in eager mode, so
on the CPU compiling no longer gains over them (``benchmarks/policy_latency.py --compile``
times both) and the compile itself takes a long time. So it is never on by default, and
only ``benchmarks/policy_latency.py --compile`` uses
:func:`compile_rollouts`, as the peer of the packed plans; ``optimus-eval`` has no flag
for it.
"""

from __future__ import annotations

import torch

from optimus_policy.errors import ConfigError


def compile_rollouts(policy) -> None:
    """Compile the per-frame encoder and the transformer of a transformer-based policy."""
    import torch._inductor.config as inductor

    transformer = getattr(policy, "transformer", None)
    if transformer is None:
        raise ConfigError(
            f"{type(policy).__name__} has no observation transformer to compile; compile "
            "a Transformer-GMM or BeT policy, or act without compiling."
        )
    inductor.freezing = True
    policy.eval()
    transformer.tokens = torch.compile(transformer.tokens, dynamic=False)
    transformer.last_output = torch.compile(transformer.last_output, dynamic=False)
