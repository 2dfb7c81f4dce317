"""What every Optimus policy class shares on top of LeRobot's ``PreTrainedPolicy``."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch
from lerobot.policies.pretrained import PreTrainedPolicy
from lerobot.utils.constants import ACTION
from torch import nn

from optimus_policy.common.config import OptimusPolicyConfig
from optimus_policy.common.ema import WeightEMA
from optimus_policy.errors import InputError, PolicyStateError


class OptimusPolicy(PreTrainedPolicy):
    """Selects the configured inputs and runs rollouts in eval mode without autograd.

    With ``config.ema_decay`` set, the policy also keeps an exponential moving average of
    its weights (:mod:`optimus_policy.common.ema`) and acts with it: eval mode holds the
    averages in the parameters, train mode the training weights. ``state_dict`` and
    ``load_state_dict`` always see the training weights as the parameters and the
    averages under ``ema.``, whichever mode the policy is in. Subclasses build their
    networks and then call :meth:`init_weight_average`.
    """

    config_class = OptimusPolicyConfig
    name = "optimus_policy"

    def __init__(self, config: OptimusPolicyConfig) -> None:
        super().__init__(config)
        config.validate_features()
        self.config = config
        self.input_keys = [*config.camera_keys, *config.low_dim_sizes()]
        self.ema: WeightEMA | None = None
        self._acting_with_ema = False

    def init_weight_average(self) -> None:
        """Start the EMA of every trainable parameter, if the config asks for one."""
        if self.config.ema_decay is not None:
            named = [(n, p) for n, p in self.named_parameters() if p.requires_grad]
            self.ema = WeightEMA(named, self.config.ema_decay)

    def _averaged_parameters(self) -> list[nn.Parameter]:
        assert self.ema is not None
        parameters = dict(self.named_parameters())
        return [parameters[name] for name in self.ema.names]

    def _swap_ema(self) -> None:
        assert self.ema is not None
        self.ema.swap(self._averaged_parameters())
        self._acting_with_ema = not self._acting_with_ema

    def train(self, mode: bool = True):
        ema = getattr(self, "ema", None)  # None while nn.Module.__init__ runs
        acting = not mode and ema is not None and self.config.act_with_ema
        # Swap in before and out after the modules switch: eval mode may change the
        # weights' memory layout (vision: channels_last), and it must then be the
        # averages that change, and the training weights that come back contiguous.
        if acting and not self._acting_with_ema:
            self._swap_ema()
        super().train(mode)
        if not acting and self._acting_with_ema:
            self._swap_ema()
        return self

    def update(self) -> None:
        """Called by ``lerobot-train`` after every optimiser step: fold the weights in."""
        if self.config.ema_decay is not None and self.ema is None:
            raise PolicyStateError(
                f"{type(self).__name__} sets ema_decay but never called init_weight_average();"
                " call it at the end of __init__."
            )
        if self.ema is not None:
            if self._acting_with_ema:
                raise PolicyStateError("update() in eval mode: call policy.train() first.")
            self.ema.update(self._averaged_parameters())

    def state_dict(self, *args, **kwargs):
        if not self._acting_with_ema:
            return super().state_dict(*args, **kwargs)
        if kwargs.get("keep_vars") or (len(args) > 2 and args[2]):
            raise InputError(
                "state_dict(keep_vars=True) in eval mode with an EMA is ambiguous: the "
                "parameters hold the averages. Call policy.train() first."
            )
        self._swap_ema()  # the detached tensors it returns keep the canonical storages
        try:
            return super().state_dict(*args, **kwargs)
        finally:
            self._swap_ema()

    def load_state_dict(self, state_dict: Mapping[str, Any], strict: bool = True, assign=False):
        acting = self._acting_with_ema
        if acting:
            self._swap_ema()
        try:
            return super().load_state_dict(state_dict, strict=strict, assign=assign)
        finally:
            if acting:
                self._swap_ema()

    def inputs(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        return {key: batch[key] for key in self.input_keys}

    @staticmethod
    def current_action(batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """The label ``(B, A)`` of each sample's current frame.

        LeRobot gives ``(B, A)`` when the config asks for no action window
        (``action_delta_indices`` is None) and ``(B, T, A)`` when it does; of a window
        the current frame is the last step.
        """
        action = batch[ACTION]
        if action.dim() == 2:
            return action
        if action.dim() == 3:
            return action[:, -1]
        raise InputError(
            f"batch['{ACTION}'] has shape {tuple(action.shape)}; expected (batch, action_dim) "
            "or (batch, steps, action_dim)."
        )

    def get_optim_params(self):
        return self.parameters()

    @torch.inference_mode()
    def select_action(self, batch: dict[str, torch.Tensor], **kwargs) -> torch.Tensor:
        """One action ``(B, A)`` for the newest observation ``batch`` (no time axis)."""
        if self.training:  # rollouts never use dropout or random crops
            self.eval()
        return self.predict_action_chunk(batch)[:, 0]
