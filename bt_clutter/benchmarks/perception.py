"""Benchmark: one perception update (render 320x240 + cloud + plane + clusters + states).

Target: at most 100 ms on one core. Prints milliseconds per stage (means over
``--repeats``), the mean, median and best total.

    bt-clutter bench perception [--repeats 30]
"""

from __future__ import annotations

import argparse

from bt_clutter.benchmarks.single_core import reexec_single_core


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--repeats", type=int, default=30)


def main(args: argparse.Namespace) -> int:
    code = reexec_single_core(["bench", "perception", "--repeats", str(args.repeats)])
    if code is not None:
        return code
    from bt_clutter.experiments.perception import benchmark

    timings = benchmark(repeats=args.repeats)
    print("one perception update, 18 bricks at 526.3 bricks/m^2, 320x240, one BLAS thread")
    for stage, ms in timings.items():
        if not stage.startswith("total"):
            print(f"  {stage:<16} {ms:7.1f} ms")
    print(f"  total (mean)     {timings['total']:7.1f} ms   median {timings['total_median']:.1f} ms"
          f"   best {timings['total_min']:.1f} ms   (target <= 100 ms)")
    return 0
