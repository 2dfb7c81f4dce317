"""``lstm_step``: BC-RNN's CPU rollout step computes what ``nn.LSTM`` computes."""

import pytest
import torch
from torch import nn

from optimus_policy.bc_rnn.lstm_step import lstm_step

from .conftest import lowdim_rollout_policy, training_batch


@pytest.mark.parametrize("start_from_zeros", [True, False])
def test_stepping_matches_the_module_over_a_sequence(start_from_zeros):
    torch.manual_seed(0)
    lstm = nn.LSTM(5, 16, num_layers=3, batch_first=True).eval()
    sequence = torch.randn(3, 6, 5)
    state = None if start_from_zeros else (torch.randn(3, 3, 16), torch.randn(3, 3, 16))
    outputs, expected = lstm(sequence, state)
    for step in range(sequence.shape[1]):
        state = lstm_step(lstm, sequence[:, step], state)
        torch.testing.assert_close(state[0][-1], outputs[:, step])
    torch.testing.assert_close(state, expected)


@pytest.mark.parametrize(
    ("kwargs", "named"),
    [({"bidirectional": True}, "bidirectional"), ({"proj_size": 4}, "proj_size")],
)
def test_lstms_it_cannot_step_are_refused(kwargs, named):
    lstm = nn.LSTM(5, 16, **kwargs)
    with pytest.raises(ValueError, match=named):
        lstm_step(lstm, torch.randn(1, 5), None)


def test_bc_rnn_rollout_carries_the_trained_sequence_state_and_resets_it():
    policy, _ = lowdim_rollout_policy("optimus_bc_rnn")
    period = policy.config.rollout_hidden_reset
    sequence = training_batch(policy, batch_size=1, seed=1)
    frames = [
        {k: v[:, t] for k, v in sequence.items() if k.startswith("observation")}
        for t in range(policy.config.rnn_horizon)
    ]
    with torch.inference_mode():
        features = policy.features(policy.inputs(sequence))
        _, over_the_sequence = policy.rnn(features)
        _, from_zeros = policy.rnn(features[:, :1])
    policy.reset()
    for frame in frames[:period]:
        policy.select_action(frame)
    torch.testing.assert_close(policy._hidden, over_the_sequence)
    policy.select_action(frames[0])  # step `period`: the state starts again from zeros
    torch.testing.assert_close(policy._hidden, from_zeros)
