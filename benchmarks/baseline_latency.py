"""Per-action latency of the ``lowdim`` baselines, beside the Transformer-GMM's.

    uv run python benchmarks/baseline_latency.py [--device cuda]

Each policy (``optimus_transformer_gmm``, ``optimus_bc_mlp``, ``optimus_bc_rnn``,
``optimus_bet``, all ``lowdim``) acts on the state observation of Optimus/Stack-v0, eager
fp32, on the threads ``optimus-eval``'s rollouts use (one on the CPU). In the same
alternating rounds it times BC-RNN's recurrent step two ways on the policy's own LSTM:
``nn.LSTM`` called on one frame, which on the CPU runs oneDNN's RNN primitive, and
``lstm_step``, the written-out step that BC-RNN's CPU rollouts use; their ratio is what
that choice buys. Records the host's speed before and after (``host_speed.py``). Writes
``benchmarks/results/baseline_latency.{json,md}``.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import torch
from device_results import write_device_results
from host_speed import host_fields, host_lines, measure_host_speed
from lerobot.configs.types import FeatureType, PolicyFeature
from policy_latency import latency_summary, time_actions

from optimus_policy.bc_rnn.lstm_step import lstm_step
from optimus_policy.evaluation.threads import rollout_threads_for

RESULTS = Path(__file__).parent / "results"
KINDS = ("optimus_transformer_gmm", "optimus_bc_mlp", "optimus_bc_rnn", "optimus_bet")
LSTM_STEP_VIA_MODULE = "BC-RNN LSTM step, nn.LSTM"
LSTM_STEP_WRITTEN_OUT = "BC-RNN LSTM step, lstm_step"


def _policy(kind: str, device: str):
    from lerobot.policies.factory import get_policy_class, make_policy_config

    import optimus_policy  # noqa: F401  (registers the policy types)

    features = {
        "observation.state": PolicyFeature(FeatureType.STATE, (9,)),
        "observation.environment_state": PolicyFeature(FeatureType.ENV, (14,)),
    }
    config = make_policy_config(
        kind,
        preset="lowdim",
        device=device,
        input_features=features,
        output_features={"action": PolicyFeature(FeatureType.ACTION, (7,))},
    )
    return get_policy_class(kind)(config).to(device).eval()


def time_lstm_steps(lstm: torch.nn.LSTM, device: str, steps: int, via_module: bool) -> list[float]:
    """Seconds per recurrent step of ``lstm`` at batch one, carrying the state."""
    generator = torch.Generator().manual_seed(0)
    frames = torch.rand(8, 1, lstm.input_size, generator=generator).to(device)
    state = None
    times = []
    with torch.inference_mode():
        for i in range(steps + 8):
            if device == "cuda":
                torch.cuda.synchronize()
            start = time.perf_counter()
            if via_module:
                _, state = lstm(frames[i % 8][:, None], state)
            else:
                state = lstm_step(lstm, frames[i % 8], state)
            if device == "cuda":
                torch.cuda.synchronize()
            if i >= 8:  # warm-up steps are not timed
                times.append(time.perf_counter() - start)
    return times


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--actions", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=5, help="alternations of the rows")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    threads = rollout_threads_for(args.device, has_cameras=False)
    torch.set_num_threads(threads)
    host_before = measure_host_speed() if args.device == "cpu" else None
    policies = {kind: _policy(kind, args.device) for kind in KINDS}
    lstm = policies["optimus_bc_rnn"].rnn
    times: dict[str, list[float]] = {
        name: [] for name in (*KINDS, LSTM_STEP_VIA_MODULE, LSTM_STEP_WRITTEN_OUT)
    }
    per_round = max(1, args.actions // args.rounds)
    # Alternating rounds expose every row to the same drift of a shared machine's speed.
    for _ in range(args.rounds):
        for kind, policy in policies.items():
            times[kind] += time_actions(policy, args.device, per_round, warmup=8)
        times[LSTM_STEP_VIA_MODULE] += time_lstm_steps(lstm, args.device, per_round, True)
        times[LSTM_STEP_WRITTEN_OUT] += time_lstm_steps(lstm, args.device, per_round, False)
    host_after = measure_host_speed() if args.device == "cpu" else None
    rows = [{"name": name, "threads": threads} | latency_summary(t) for name, t in times.items()]
    by_name = {row["name"]: row for row in rows}
    module_over_step = (
        by_name[LSTM_STEP_VIA_MODULE]["median_ms"] / by_name[LSTM_STEP_WRITTEN_OUT]["median_ms"]
    )
    report = {
        "device": args.device,
        "threads": threads,
        "rows": rows,
        "lstm_module_over_lstm_step": module_over_step,
        **host_fields(host_before, host_after),
    }
    lines = [
        f"# lowdim policies: latency per action ({args.device}, eager fp32, {threads} thread(s))",
        "",
        "| row | median ms | p90 ms |",
        "|---|---:|---:|",
        *(f"| {r['name']} | {r['median_ms']:.2f} | {r['p90_ms']:.2f} |" for r in rows),
        "",
        f"BC-RNN's LSTM step, nn.LSTM / lstm_step: {module_over_step:.2f}x "
        "(BC-RNN's rollouts use lstm_step on the CPU and nn.LSTM elsewhere).",
        *host_lines(host_before, host_after),
    ]
    markdown = "\n".join(lines) + "\n"
    write_device_results(args.out, "baseline_latency", args.device, report, markdown)
    print(markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
