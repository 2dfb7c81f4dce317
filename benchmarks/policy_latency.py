"""Per-action latency of the policies, cached and naive, against the TAMP expert's.

    uv run python benchmarks/policy_latency.py [--device cuda] [--compile]

For each preset (``30M``, ``100M``, ``lowdim``) the Transformer-GMM acts on a realistic
observation (two 84x84 cameras and proprioception, or state only for ``lowdim``) with
``cache_rollout_tokens`` on (encode only the new frame) and off (re-encode the window,
robomimic's way); on the CPU, each cached preset once more with the eager transformer
instead of the packed one (``pack_cpu_transformer``), and the camera presets with the
eager ResNet trunk instead of the packed one (``pack_cpu_encoders``), their peers. Latency
is the median over steady-state actions of ``select_action``, eager (float32 but for the
bf16-trunk rows), on CUDA or on the CPU threads that ``optimus-eval``'s rollouts use
(``evaluation.threads``: ``--threads`` for the camera presets, one for ``lowdim``, whose
batch-one products are too small to split),
plus a ``lowdim cached`` row at ``--threads`` as the peer of that choice; a preset's
variants are timed in alternating rounds (``--rounds``), so that a shared machine's
drifting speed hits them alike. On the CPU the camera presets also act once with the
packed trunk in bfloat16 (``cpu_encoder_dtype``), on the same weights, with how far its
features are from float32's; every preset once with the packed transformer in bfloat16
(``cpu_transformer_dtype``), with how far its outputs are, and the camera presets once
with both. ``--compile`` adds the opt-in compiled path
(``torch.compile`` with freezing) for ``30M``. In the same run, the TAMP expert's compute
per action (its up-front plan plus control, divided by its actions) on Optimus/Stack-v0,
as in the paper's timing table. On the CPU it counts each preset's arithmetic per action,
cached and naive (``step_arithmetic.py``), so that each timed row reads as a rate, beside
the host's matrix-product rate and the rate each target asks for. Before and after the
timings it records the host's speed
(``host_speed.py``: cached and streaming matrix products, memory bandwidth, load), so that runs on
other machines, or in another hour, can be compared. Writes
``benchmarks/results/policy_latency.{json,md}``.
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from device_results import write_device_results
from host_speed import host_fields, host_lines, measure_host_speed
from lerobot.configs.types import FeatureType, PolicyFeature
from step_arithmetic import StepArithmetic, count_step_arithmetic

from optimus_policy.common.cpu_features import (
    bf16_convolutions_supported,
    cpu_name,
    native_bf16_supported,
)
from optimus_policy.evaluation.threads import rollout_threads_for

RESULTS = Path(__file__).parent / "results"
TARGETS_MS = {"30M cached": 15.0, "lowdim cached": 3.0, "30M compiled": 8.0}
PAPER_GPU_MS = 21.0


@dataclass(frozen=True)
class Variant:
    """One timed way of acting: token caching, the packed plans, and the CPU threads."""

    cached: bool
    packed_trunk: bool
    threads: int
    packed_transformer: bool = True
    trunk_dtype: str = "float32"  # the packed trunk's precision (cpu_encoder_dtype)
    transformer_dtype: str = "float32"  # the packed transformer's (cpu_transformer_dtype)


def _features(cameras: bool) -> dict[str, PolicyFeature]:
    features = {"observation.state": PolicyFeature(FeatureType.STATE, (9,))}
    features["observation.environment_state"] = PolicyFeature(FeatureType.ENV, (14,))
    if cameras:
        for name in ("front", "wrist"):
            features[f"observation.images.{name}"] = PolicyFeature(FeatureType.VISUAL, (3, 84, 84))
    return features


def _policy(preset: str, device: str, variant: Variant):
    from optimus_policy.transformer_gmm.configuration_transformer_gmm import (
        OptimusTransformerGMMConfig,
    )
    from optimus_policy.transformer_gmm.modeling_transformer_gmm import OptimusTransformerGMMPolicy

    config = OptimusTransformerGMMConfig(
        preset=preset,
        device=device,
        cache_rollout_tokens=variant.cached,
        pack_cpu_encoders=variant.packed_trunk,
        pack_cpu_transformer=variant.packed_transformer,
        cpu_encoder_dtype=variant.trunk_dtype,
        cpu_transformer_dtype=variant.transformer_dtype,
        input_features=_features(preset != "lowdim"),
        output_features={"action": PolicyFeature(FeatureType.ACTION, (7,))},
    )
    return OptimusTransformerGMMPolicy(config).to(device).eval()


def time_actions(policy, device: str, actions: int, warmup: int) -> list[float]:
    """Seconds per ``select_action`` over ``actions`` steps of a fresh rollout."""
    generator = torch.Generator().manual_seed(0)
    frames = [
        {
            k: torch.rand(1, *f.shape, generator=generator).to(device)
            for k, f in policy.config.input_features.items()
        }
        for _ in range(8)
    ]
    policy.reset()
    for i in range(warmup):
        policy.select_action(frames[i % 8])
    times = []
    for i in range(actions):
        if device == "cuda":
            torch.cuda.synchronize()
        start = time.perf_counter()
        policy.select_action(frames[i % 8])
        if device == "cuda":
            torch.cuda.synchronize()
        times.append(time.perf_counter() - start)
    return times


def measure_interleaved(
    policies: dict, threads: dict[str, int], device: str, actions: int, rounds: int
) -> dict:
    """Per-action latency of each policy on its ``threads``, measured in alternating rounds.

    On a shared machine the speed drifts by tens of percent over minutes; alternating
    the variants of one preset exposes them to the same drift, so their ratios hold.
    """
    times: dict[str, list[float]] = {name: [] for name in policies}
    for _ in range(rounds):
        for name, policy in policies.items():
            torch.set_num_threads(threads[name])
            times[name] += time_actions(policy, device, max(1, actions // rounds), warmup=8)
    return {name: latency_summary(samples) for name, samples in times.items()}


def latency_summary(seconds: list[float]) -> dict[str, float]:
    """The median and 90th percentile, in milliseconds, of per-action ``seconds``."""
    ms = np.array(seconds) * 1e3
    return {"median_ms": float(np.median(ms)), "p90_ms": float(np.percentile(ms, 90))}


def expert_per_action(episodes: int) -> dict:
    import gymnasium as gym

    import optimus_envs  # noqa: F401
    from optimus_tamp.datagen.episode import run_expert_episode
    from optimus_tamp.execution.expert import TampExpert

    expert = TampExpert(gym.make("Optimus/Stack-v0", obs_type="state"))
    per_action = []
    for seed in range(20_000, 20_000 + episodes):
        record = run_expert_episode(expert, seed)
        compute = record.plan_time_s + record.extras["compute_time_s"]
        per_action.append(compute / max(record.length, 1))
    return {"median_ms": 1e3 * float(np.median(per_action)), "episodes": episodes}


def trunk_feature_error(policy, reference) -> float:
    """The largest relative RMS difference between two policies' camera-trunk features.

    Both policies hold the same weights; each encodes the same frame with its own packed
    plan, so this is the precision's effect alone (on random weights and images).
    """
    generator = torch.Generator().manual_seed(1)
    errors = []
    with torch.inference_mode():
        for key, encoder in policy.transformer.features.encoders.items():
            images = torch.rand(1, 3, 76, 76, generator=generator)
            other = reference.transformer.features.encoders[key]
            got = encoder.packed_trunk(encoder.trunk, images)
            want = other.packed_trunk(other.trunk, images)
            errors.append(relative_rms(got, want))
    return max(errors)


def transformer_output_error(policy, reference) -> float:
    """The relative RMS difference between two policies' newest transformer outputs.

    Both hold the same weights and get the same window of random tokens, each through its
    own packed plan, so this is the transformer precision's effect alone.
    """
    generator = torch.Generator().manual_seed(2)
    tokens = torch.randn(1, 8, reference.transformer.token.out_features, generator=generator)
    with torch.inference_mode():
        got = policy.transformer.last_output(tokens)
        want = reference.transformer.last_output(tokens)
    return relative_rms(got, want)


def relative_rms(got: torch.Tensor, want: torch.Tensor) -> float:
    """``got``'s RMS distance from ``want``, relative to ``want``'s RMS."""
    return float((got - want).pow(2).mean().sqrt() / want.pow(2).mean().sqrt())


def _precision_line(
    by_name: dict, peer: str, costs: dict[str, float], heading: str, error_key: str, measured: str
) -> str | None:
    """The summary line of one bf16 peer: each preset's time ratio (``costs``, from
    :func:`_peer_ratios`) and its output error."""
    if not costs:
        return None
    return (
        heading
        + ", ".join(
            f"{p} {r:.2f}x, {measured} "
            f"{100 * by_name[f'{p} cached, {peer}'][error_key]:.2f}% off (relative RMS)"
            for p, r in costs.items()
        )
        + "."
    )


def _peer_ratios(by_name: dict, peer: str) -> dict[str, float]:
    """Per preset, the median of ``"<preset> cached, <peer>"`` over ``"<preset> cached"``."""
    return {
        p: by_name[f"{p} cached, {peer}"]["median_ms"] / by_name[f"{p} cached"]["median_ms"]
        for p in ("30M", "100M", "lowdim")
        if f"{p} cached, {peer}" in by_name
    }


def arithmetic_lines(
    arithmetic: dict[str, StepArithmetic], by_name: dict, sgemm_gflops: float
) -> list[str]:
    """What each action computes, the rate each timed path reached, and the rate each
    target asks for (a compiled or bf16 row does the cached row's arithmetic)."""
    counts = ", ".join(
        f"{name} {a.gflop:.3g} GFLOP" + (f" (trunks {a.trunk_gflop:.3g})" if a.trunk_gflop else "")
        for name, a in arithmetic.items()
    )
    reached = ", ".join(
        f"{name} {arithmetic[_arithmetic_key(name)].gflops_at(by_name[name]['median_ms']):.0f}"
        for name in by_name
        if _arithmetic_key(name) in arithmetic and "," not in name
    )
    asked = ", ".join(
        f"{name} <= {target:.0f} ms: {arithmetic[_arithmetic_key(name)].gflops_at(target):.0f}"
        for name, target in TARGETS_MS.items()
    )
    return [
        f"Arithmetic per action (`step_arithmetic.py`, counted by torch on the eager float32 "
        f"path): {counts}. GFLOPS reached: {reached} (sgemm {sgemm_gflops:.0f}, the faster of "
        f"before and after). GFLOPS the targets ask for: {asked}."
    ]


def _arithmetic_key(row_name: str) -> str:
    """The counted path whose arithmetic a timed row does: a compiled row the cached one's."""
    preset, path = row_name.split(",")[0].split(" ", 1)
    return f"{preset} {'cached' if path == 'compiled' else path}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--actions", type=int, default=200)
    parser.add_argument("--rounds", type=int, default=5, help="alternations of the variants")
    parser.add_argument("--compile", action="store_true")
    parser.add_argument("--expert-episodes", type=int, default=10)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    torch.set_num_threads(args.threads)
    host_before = measure_host_speed() if args.device == "cpu" else None
    rows = []
    arithmetic: dict[str, StepArithmetic] = {}
    # Rows this CPU cannot run, by name, with their thread count: reported, not measured.
    unsupported: dict[str, int] = {}
    for preset in ("30M", "100M", "lowdim"):
        cameras = preset != "lowdim"
        threads = rollout_threads_for(args.device, cameras)  # as optimus-eval's rollouts
        if args.device == "cpu":
            for cached, path in ((True, "cached"), (False, "naive")):
                eager = Variant(cached, False, threads, packed_transformer=False)
                arithmetic[f"{preset} {path}"] = count_step_arithmetic(
                    _policy(preset, "cpu", eager)
                )
        # The eager rows are the peers of the packed plans (common/packed_trunk and
        # common/packed_gpt), and the lowdim row on --threads the peer of its rollout's
        # single thread.
        variants = {f"{preset} cached": Variant(True, True, threads)}
        if args.device == "cpu":
            variants[f"{preset} cached, eager transformer"] = Variant(True, True, threads, False)
            variants[f"{preset} cached, bf16 transformer"] = Variant(
                True, True, threads, transformer_dtype="bfloat16"
            )
        if cameras and args.device == "cpu":
            variants[f"{preset} cached, eager trunk"] = Variant(True, False, threads)
            bf16_trunks = {
                f"{preset} cached, bf16 trunk": Variant(
                    True, True, threads, trunk_dtype="bfloat16"
                ),
                f"{preset} cached, bf16 trunk + transformer": Variant(
                    True, True, threads, trunk_dtype="bfloat16", transformer_dtype="bfloat16"
                ),
            }
            if bf16_convolutions_supported():
                variants.update(bf16_trunks)
            else:  # oneDNN cannot pack bf16 convolutions here (common/cpu_features)
                unsupported.update(dict.fromkeys(bf16_trunks, threads))
        if threads != args.threads:
            variants[f"{preset} cached, {args.threads} threads"] = Variant(True, True, args.threads)
        variants[f"{preset} naive"] = Variant(False, True, threads)
        compile_s = None
        if args.compile and preset == "30M":
            # Inductor freezes the eager trunk itself; the packed plan is never traced.
            variants["30M compiled"] = Variant(True, False, threads)
        policies = {
            name: _policy(preset, args.device, variant) for name, variant in variants.items()
        }
        reference = policies[f"{preset} cached"]
        for name, variant in variants.items():  # the same weights: only the precision differs
            if "bfloat16" in (variant.trunk_dtype, variant.transformer_dtype):
                policies[name].load_state_dict(reference.state_dict())
        if "30M compiled" in policies:
            from optimus_policy.common.compile import compile_rollouts

            started = time.perf_counter()
            compile_rollouts(policies["30M compiled"])
            time_actions(policies["30M compiled"], args.device, 3, 3)  # triggers compilation
            compile_s = time.perf_counter() - started
        results = measure_interleaved(
            policies,
            {name: variant.threads for name, variant in variants.items()},
            args.device,
            args.actions,
            args.rounds,
        )
        torch.set_num_threads(args.threads)
        for name, variant in variants.items():
            row = {
                "name": name,
                "preset": preset,
                "cached": variant.cached,
                "packed_trunk": variant.packed_trunk and cameras and args.device == "cpu",
                "packed_transformer": variant.packed_transformer and args.device == "cpu",
                "compiled": name.endswith("compiled"),
                "threads": variant.threads,
                "trunk_dtype": variant.trunk_dtype if cameras else None,
                "transformer_dtype": variant.transformer_dtype,
            } | results[name]
            if variant.trunk_dtype != "float32":
                row["trunk_feature_rel_rms"] = trunk_feature_error(policies[name], reference)
            if variant.transformer_dtype != "float32":
                row["transformer_output_rel_rms"] = transformer_output_error(
                    policies[name], reference
                )
            if row["compiled"]:
                row["compile_s"] = compile_s
            rows.append(row)
            print(name, results[name], flush=True)
    host_after = measure_host_speed() if args.device == "cpu" else None
    expert = expert_per_action(args.expert_episodes)
    by_name = {r["name"]: r for r in rows}
    ratios = {
        p: by_name[f"{p} naive"]["median_ms"] / by_name[f"{p} cached"]["median_ms"]
        for p in ("30M", "100M", "lowdim")
    }
    packing_gains = _peer_ratios(by_name, "eager trunk")
    bf16_costs = _peer_ratios(by_name, "bf16 trunk")  # < 1: bf16 is faster
    bf16_transformer_costs = _peer_ratios(by_name, "bf16 transformer")
    bf16_both_costs = _peer_ratios(by_name, "bf16 trunk + transformer")
    transformer_gains = _peer_ratios(by_name, "eager transformer")
    more_threads = f"lowdim cached, {args.threads} threads"
    thread_gain = (
        by_name[more_threads]["median_ms"] / by_name["lowdim cached"]["median_ms"]
        if more_threads in by_name
        else None
    )
    report = {
        "device": args.device,
        "threads": args.threads,
        "rows": rows,
        "naive_over_cached": ratios,
        "eager_trunk_over_packed": packing_gains,
        "bf16_trunk_over_float32": bf16_costs,
        "bf16_transformer_over_float32": bf16_transformer_costs,
        "bf16_trunk_and_transformer_over_float32": bf16_both_costs,
        "native_bf16": native_bf16_supported(),
        "bf16_convolutions": bf16_convolutions_supported(),
        "unsupported_rows": sorted(unsupported),
        "eager_transformer_over_packed": transformer_gains,
        "lowdim_threads_over_rollout_threads": thread_gain,
        "tamp_expert_per_action_ms": expert["median_ms"],
        "step_arithmetic": {p: a.as_dict() for p, a in arithmetic.items()},
        "paper_gpu_ms": PAPER_GPU_MS,
        **host_fields(host_before, host_after),
    }
    lines = [
        f"# Policy latency per action ({args.device}, eager; float32 but for the bf16 rows)",
        "",
        "| policy | threads | median ms | p90 ms | target |",
        "|---|---:|---:|---:|---|",
    ]
    for row in rows:
        target = TARGETS_MS.get(row["name"])
        lines.append(
            f"| {row['name']} | {row['threads'] if args.device == 'cpu' else '-'} | "
            f"{row['median_ms']:.2f} | {row['p90_ms']:.2f} | "
            + (f"<= {target:.0f} ms" if target and args.device == "cpu" else "")
            + " |"
        )
    for name, threads in unsupported.items():
        lines.append(f"| {name} | {threads} | unsupported on this CPU | | |")
    lines.append(f"| TAMP expert (plan + control per action) | - | {expert['median_ms']:.2f} | | |")
    if unsupported:
        lines += [
            "",
            f"Unsupported rows: this CPU ({cpu_name()}) has neither AVX-512 (BW, VL, DQ) nor "
            "AVX-NE-CONVERT, which oneDNN needs to pack bf16 convolutions, so the bf16 "
            "camera trunk is refused here (`optimus_policy.common.cpu_features`).",
        ]
    lines += [
        "",
        "Naive / cached: "
        + ", ".join(f"{p} {r:.2f}x" for p, r in ratios.items())
        + f" (target >= 2.5x for 30M). The paper's policy: {PAPER_GPU_MS:.0f} ms on an RTX 3090.",
    ]
    if packing_gains:
        lines.append(
            "Eager trunk / packed trunk (BatchNorm folded, oneDNN pre-packed weights): "
            + ", ".join(f"{p} {r:.2f}x" for p, r in packing_gains.items())
            + "."
        )
    precision_lines = (
        _precision_line(
            by_name,
            "bf16 trunk",
            bf16_costs,
            "bf16 trunk / float32 packed trunk (`cpu_encoder_dtype=bfloat16`, "
            + ("native" if native_bf16_supported() else "emulated: no native")
            + " bf16 on this CPU): ",
            "trunk_feature_rel_rms",
            "features",
        ),
        _precision_line(
            by_name,
            "bf16 transformer",
            bf16_transformer_costs,
            "bf16 transformer / float32 packed transformer (`cpu_transformer_dtype=bfloat16`, "
            "products as CPU autocast trains them): ",
            "transformer_output_rel_rms",
            "outputs",
        ),
    )
    lines += [line for line in precision_lines if line is not None]
    if bf16_both_costs:
        lines.append(
            "bf16 trunk + transformer / float32 packed: "
            + ", ".join(f"{p} {r:.2f}x" for p, r in bf16_both_costs.items())
            + "."
        )
    if transformer_gains:
        lines.append(
            "Eager transformer / packed transformer (newest position only in the last "
            "layer; MKL pre-packed weights on one thread): "
            + ", ".join(f"{p} {r:.2f}x" for p, r in transformer_gains.items())
            + "."
        )
    if thread_gain is not None:
        lines.append(
            f"lowdim on {args.threads} threads / on its rollouts' "
            f"{by_name['lowdim cached']['threads']}: {thread_gain:.2f}x."
        )
    if arithmetic:
        lines += arithmetic_lines(
            arithmetic, by_name, max(host_before.sgemm_gflops, host_after.sgemm_gflops)
        )
    lines += host_lines(host_before, host_after)
    markdown = "\n".join(lines) + "\n"
    write_device_results(args.out, "policy_latency", args.device, report, markdown)
    print(markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
