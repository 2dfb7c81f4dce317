"""Evaluation on held-out TAMP problems: :func:`evaluate` an :class:`EvalConfig`.

``optimus-eval`` (``optimus_policy.evaluation.cli``) is a thin command line over it; the
rollouts themselves run in :mod:`optimus_policy.sim`.
"""

from optimus_policy.evaluation.protocol import (
    Baseline,
    EvalConfig,
    EvalResult,
    PolicyEvaluation,
    evaluate,
)

__all__ = ["Baseline", "EvalConfig", "EvalResult", "PolicyEvaluation", "evaluate"]
