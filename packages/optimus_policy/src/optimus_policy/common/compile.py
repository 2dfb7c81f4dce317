"""Opt-in compiled rollouts: ``torch.compile`` with Inductor's weight freezing.

Freezing folds the (constant, at evaluation) weights into the compiled graph, which is
what makes compiling pay off at batch size one on a CPU. Compiling takes tens of seconds,
so it is never on by default; :func:`compile_rollouts` is used by ``optimus-eval
--compile`` and ``benchmarks/policy_latency.py --compile``.
"""

from __future__ import annotations

import torch


def compile_rollouts(policy) -> None:
    """Compile the per-frame encoder and the transformer of a transformer-based policy."""
    import torch._inductor.config as inductor

    transformer = getattr(policy, "transformer", None)
    if transformer is None:
        raise ValueError(f"{type(policy).__name__} has no observation transformer to compile.")
    inductor.freezing = True
    policy.eval()
    transformer.tokens = torch.compile(transformer.tokens, dynamic=False)
    transformer.last_output = torch.compile(transformer.last_output, dynamic=False)
