"""What the packed CPU inference plans (camera trunk, transformer) share.

A plan re-lays a module's weights out once for fast batch-one inference on a CPU. Two
things make that safe, and both live here:

- :func:`plan_applies`: a plan stands in for its module only where it gives the same
  outputs (up to the precision it was asked to run in: the opt-in bf16 of either plan):
  eval mode, no autograd, float32 inputs on the CPU, not under ``torch.compile`` (whose
  own weight freezing packs the graph) or autocast (whose dtype the plan would ignore).
- :class:`PlanCache`: plans are built per input shape on first use and dropped as soon as
  any parameter or buffer of the module changes (:class:`WeightSnapshot`), so that a plan
  never acts with stale weights. Copies and pickles start empty, since a plan's tensors
  belong to the module it was built from, and keep the precision the plans run in.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable

import torch
from torch import nn

from optimus_policy.errors import ConfigError


def plan_applies(module: nn.Module, inputs: torch.Tensor, weight: torch.Tensor) -> bool:
    """Whether a CPU inference plan of ``module`` may run on ``inputs`` (float32 tensors).

    ``weight`` is one of the module's weights: it tells where the module lives.
    """
    return (
        not module.training
        and not torch.is_grad_enabled()
        and not torch.compiler.is_compiling()
        and not torch.is_autocast_enabled("cpu")
        and inputs.device.type == "cpu"
        and inputs.dtype == torch.float32
        and weight.device.type == "cpu"
    )


class WeightSnapshot:
    """Every parameter and buffer slot of a module, as it was when a plan was built.

    A slot counts as changed when it holds another tensor (reassigned), the same tensor
    on other storage (moved by ``.to()`` or an EMA swap), or the same storage at a new
    version (written in place). Writes through ``tensor.data`` bypass the version
    counter, so the owning modules also drop their plans at every mode switch.
    """

    def __init__(self, module: nn.Module) -> None:
        self._slots = [
            (slots, name, tensor, tensor.data_ptr(), tensor._version)
            for submodule in module.modules()
            for slots in (submodule._parameters, submodule._buffers)
            for name, tensor in slots.items()
            if tensor is not None
        ]

    def unchanged(self) -> bool:
        for slots, name, tensor, data_ptr, version in self._slots:
            current = slots.get(name)
            if (
                current is not tensor
                or current.data_ptr() != data_ptr
                or current._version != version
            ):
                return False
        return True


class PlanCache[Plan]:
    """Plans of one module keyed by input shape, rebuilt whenever the module's weights change.

    The module is passed at every call rather than held, so that copies of the owning
    module bring their own weights. ``dtype`` is the precision the plans compute in
    (float32, or bfloat16 on request); their inputs and outputs stay float32.
    """

    #: Shapes kept packed at once: the cached rollout (one frame) and the naive one (the
    #: whole window) alternate in the latency benchmark.
    max_plans = 4
    dtypes = (torch.float32, torch.bfloat16)

    def __init__(self, dtype: torch.dtype = torch.float32) -> None:
        if dtype not in self.dtypes:
            raise ConfigError(f"{type(self).__name__} runs in float32 or bfloat16, not {dtype}.")
        self.dtype = dtype
        self._plans: dict[Hashable, Plan] = {}
        self._snapshot: WeightSnapshot | None = None

    def clear(self) -> None:
        self._plans.clear()
        self._snapshot = None

    def plan(self, module: nn.Module, key: Hashable, build: Callable[[], Plan]) -> Plan:
        """The plan for ``key``, built by ``build`` if missing or if the weights changed."""
        # Walking the modules costs far more than checking the slots found at the last
        # walk, so walk only after a change.
        if self._snapshot is None or not self._snapshot.unchanged():
            self.clear()
            self._snapshot = WeightSnapshot(module)
        plan = self._plans.get(key)
        if plan is None:
            if len(self._plans) >= self.max_plans:
                self._plans.pop(next(iter(self._plans)))
            plan = self._plans[key] = build()
        return plan

    def __deepcopy__(self, memo) -> PlanCache:
        return type(self)(self.dtype)

    def __getstate__(self) -> dict:
        return {"dtype": self.dtype}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state.get("dtype", torch.float32))  # pickles from before bf16
