"""One step of an ``nn.LSTM``, written out, for batch-one rollouts on the CPU.

PyTorch runs ``nn.LSTM`` on the CPU through oneDNN's RNN primitive
(``aten::mkldnn_rnn_layer``). For training batches that is the fast path, but a rollout
calls the LSTM once per action on a single frame, and there oneDNN costs several times
the matrix products themselves: a profile of BC-RNN's LSTM step (2 layers, hidden 1000,
one thread) put almost all of it in ``mkldnn_rnn_layer`` (oneDNN's issue #837 reports its
LSTM slow at batch size one too), and this function, or ``nn.LSTM`` with oneDNN switched
off, steps several times faster. ``benchmarks/baseline_latency.py`` times the two steps
side by side. With oneDNN off, training batches get slower, so training keeps
``nn.LSTM``.

Switching oneDNN off around the call (``torch.backends.mkldnn.flags``) would flip a
process-wide flag under any other thread, so the step is written out instead: PyTorch's
documented LSTM equations, on the module's own parameters, gates in its order (input,
forget, cell, output).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from optimus_policy.errors import ConfigError

LSTMState = tuple[torch.Tensor, torch.Tensor]


def check_steppable(lstm: nn.LSTM) -> None:
    """Raise unless ``lstm_step`` computes exactly what ``lstm`` does."""
    unsupported = {
        "bidirectional": lstm.bidirectional,
        "proj_size": lstm.proj_size != 0,
        "no bias": not lstm.bias,
    }
    if any(unsupported.values()):
        names = ", ".join(name for name, present in unsupported.items() if present)
        raise ConfigError(
            f"lstm_step supports a unidirectional nn.LSTM with biases and no projection; "
            f"this one has {names}. Step it with the module itself."
        )


def lstm_step(lstm: nn.LSTM, inputs: torch.Tensor, state: LSTMState | None) -> LSTMState:
    """Advance ``lstm`` by one step; returns ``(h, c)``, each ``(layers, batch, hidden)``.

    ``inputs`` is ``(batch, input_size)``; ``state`` is ``(h, c)`` as ``nn.LSTM`` returns
    it, or ``None`` for zeros, as ``nn.LSTM`` takes it. The last layer's output is
    ``h[-1]``. Dropout between layers is not applied: this is for evaluation.
    """
    check_steppable(lstm)
    if state is None:
        zeros = inputs.new_zeros(lstm.num_layers, inputs.shape[0], lstm.hidden_size)
        state = (zeros, zeros)
    hidden, cell = state
    new_hidden, new_cell = [], []
    layer_input = inputs
    for layer in range(lstm.num_layers):
        gates = F.linear(
            layer_input, getattr(lstm, f"weight_ih_l{layer}"), getattr(lstm, f"bias_ih_l{layer}")
        ) + F.linear(
            hidden[layer], getattr(lstm, f"weight_hh_l{layer}"), getattr(lstm, f"bias_hh_l{layer}")
        )
        input_gate, forget_gate, cell_gate, output_gate = gates.chunk(4, dim=-1)
        kept = torch.sigmoid(forget_gate) * cell[layer]
        layer_cell = kept + torch.sigmoid(input_gate) * torch.tanh(cell_gate)
        layer_input = torch.sigmoid(output_gate) * torch.tanh(layer_cell)
        new_hidden.append(layer_input)
        new_cell.append(layer_cell)
    return torch.stack(new_hidden), torch.stack(new_cell)
