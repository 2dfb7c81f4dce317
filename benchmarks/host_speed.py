"""How fast this machine is at the work a batch-one policy step does.

Latency targets set on one machine do not transfer to another, and a shared machine's
speed drifts within the hour, so the latency benchmark records, before and after its
timings, three numbers that let a reader compare runs across machines and hours:

- ``sgemm_gflops``: a 1024x1024 float32 matrix product, which runs from cache and shows
  the arithmetic peak the BLAS reaches on the benchmark's threads;
- ``streaming_gemm_gflops``: eight-row products against 64 MB of weights, the shape of a
  transformer step at batch size one, whose weights do not stay in cache between calls
  and so come from memory, which neighbouring tenants share;
- ``read_gbps``: the memory read bandwidth, summing a 256 MB tensor.

Each is the median of a few repeats; higher is faster. The streaming product does 16 FLOP
per 4-byte weight, so its GFLOPS over 4 are the GB/s of weights it streams; set against
``read_gbps``, they say how far the small products fall short of what the memory could
feed them.
"""

from __future__ import annotations

import os
import platform
import time
from dataclasses import asdict, dataclass

import torch

STREAMED_WEIGHTS = 16  # 1024x1024 float32 each: 64 MB, more than this CPU's 32 MB L3
READ_BYTES = 256 * 2**20
ROWS = 8  # the context window: a batch-one step multiplies 8 tokens by every weight


@dataclass(frozen=True)
class HostSpeed:
    cpu: str
    logical_cpus: int
    threads: int
    load_average_1min: float
    sgemm_gflops: float
    streaming_gemm_gflops: float
    read_gbps: float

    def as_dict(self) -> dict:
        return asdict(self)

    def line(self) -> str:
        return (
            f"{self.cpu}, {self.threads} of {self.logical_cpus} CPUs, "
            f"load {self.load_average_1min:.2f}: "
            f"sgemm {self.sgemm_gflops:.0f} GFLOPS, 8-row streaming GEMM "
            f"{self.streaming_gemm_gflops:.1f} GFLOPS, memory read {self.read_gbps:.1f} GB/s"
        )


def cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as cpuinfo:
            for line in cpuinfo:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _median_seconds(work, repeats: int) -> float:
    work()  # warm-up: allocations, BLAS thread start
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return sorted(times)[len(times) // 2]


def measure_host_speed(repeats: int = 7) -> HostSpeed:
    """Measure on the current torch threads (``torch.set_num_threads`` first)."""
    generator = torch.Generator().manual_seed(0)
    a = torch.rand(1024, 1024, generator=generator)
    b = torch.rand(1024, 1024, generator=generator)
    sgemm_s = _median_seconds(lambda: a @ b, repeats)
    weights = [torch.rand(1024, 1024, generator=generator) for _ in range(STREAMED_WEIGHTS)]
    rows = torch.rand(ROWS, 1024, generator=generator)

    def stream() -> None:
        for weight in weights:
            torch.nn.functional.linear(rows, weight)

    stream_s = _median_seconds(stream, repeats)
    sweep = torch.rand(READ_BYTES // 4, generator=generator)
    read_s = _median_seconds(sweep.sum, repeats)
    return HostSpeed(
        cpu=cpu_name(),
        logical_cpus=os.cpu_count() or 1,
        threads=torch.get_num_threads(),
        load_average_1min=os.getloadavg()[0],
        sgemm_gflops=2 * 1024**3 / sgemm_s / 1e9,
        streaming_gemm_gflops=STREAMED_WEIGHTS * 2 * ROWS * 1024**2 / stream_s / 1e9,
        read_gbps=READ_BYTES / read_s / 1e9,
    )


def host_fields(before: HostSpeed | None, after: HostSpeed | None) -> dict[str, dict | None]:
    """The JSON fields a benchmark records for the host's speed around its timings."""
    return {
        "host_before": before and before.as_dict(),
        "host_after": after and after.as_dict(),
    }


def host_lines(before: HostSpeed | None, after: HostSpeed | None) -> list[str]:
    """The markdown lines for the same (none where a GPU run measured no host speed)."""
    if before is None or after is None:
        return []
    return ["", f"Host before: {before.line()}.", f"Host after: {after.line()}."]


if __name__ == "__main__":
    print(measure_host_speed().line())
