"""Benchmark: build and sample a 10-hop plan at 1 kHz (target ≤ 2 ms on the 2-core reference machine).

Run: ``.venv/bin/python bench/bench_planner.py``. Prints the median and the best of many repetitions.
"""

from __future__ import annotations

import statistics
import time

from core import plan_hop, preset


def main() -> None:
    """Time plan_hop + sample(1000 Hz) for the default preset with 10 hops and print the figures."""
    params = preset("default").replace(hops=10)
    plan = plan_hop(params)
    n = len(plan.sample(1000.0))
    for _ in range(20):  # warm up
        plan_hop(params).sample(1000.0)
    build, total = [], []
    for _ in range(300):
        t0 = time.perf_counter()
        p = plan_hop(params)
        t1 = time.perf_counter()
        p.sample(1000.0)
        t2 = time.perf_counter()
        build.append(t1 - t0)
        total.append(t2 - t0)
    print(f"10-hop plan, {plan.duration:.3f} s of motion, {n} samples at 1 kHz")
    print(f"build           median {1e3 * statistics.median(build):.3f} ms  best {1e3 * min(build):.3f} ms")
    print(f"build + sample  median {1e3 * statistics.median(total):.3f} ms  best {1e3 * min(total):.3f} ms")


if __name__ == "__main__":
    main()
