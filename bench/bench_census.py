"""Benchmark and census: 240 ordinary designs per robot through the whole pipeline at 200 Hz (issue 10).

Run: ``.venv/bin/python bench/bench_census.py [--workers N] [ROBOT ...]`` (default: compliant_biped, talos,
robot/g1/robot.toml; N: the machine's cores, the designs shared between that many processes).
Prints, per robot, how many designs plan, produce references (the rest refused, by reason), come out clean,
exceed limits or carry warnings, forward designs apart, against the bound: the designs whose legs, with the
trunk held upright along the planned support CoM, keep the ankle, knee and hip speeds within the robot's own
limits (robot.toml / URDF). Also the time of each census (target ≤ 20 s on the default robot) and of the 10-hop
1 kHz ``design_hop`` of the default preset (target ≤ 300 ms).
"""

from __future__ import annotations

import os
import re
import statistics
import sys
import time
from collections import Counter

import robot
from core import design_hop, design_params
from core.census import census, grid_for
from core.plan.planner import plan_hop
from core.plan.ramps import SWINGS


def _table(result: object) -> None:
    from core.census import Census

    assert isinstance(result, Census)
    planned = result.count()
    refs = planned - result.count("refused")
    clean, bound = result.count("feasible"), result.count(bound=True)
    clean_in_bound = result.count("feasible", bound=True)
    print(f"  planned {planned} of {len(result.rows)}; references {refs} ({100 * refs / max(planned, 1):.0f} %)")
    print(
        f"  clean {clean} (forward {result.count('feasible', forward=True)}), with warnings "
        f"{result.count('feasible with warnings')}, exceeds limits {result.count('exceeds limits')}"
    )
    print(
        f"  bound (upright trunk in support within the speed limits): {bound} (forward "
        f"{result.count(bound=True, forward=True)}); clean among them {clean_in_bound} "
        f"({100 * clean_in_bound / max(bound, 1):.0f} %)"
    )
    physics = result.count(bound=True, physics=True)
    clean_physics = result.count("feasible", bound=True, physics=True)
    print(
        f"  within both bounds (and the L_y program keeps the trunk within 5°/10° and the speeds within limits): "
        f"{physics} (forward {result.count(bound=True, physics=True, forward=True)}); clean among them "
        f"{clean_physics} ({100 * clean_physics / max(physics, 1):.0f} %)"
    )
    swings = Counter(row.swing for row in result.rows if row.swing is not None)
    print(
        "  swing (of core.plan.ramps.SWINGS, pick-up share, clearance ratio): "
        + ", ".join(f"{i + 1} {SWINGS[i]}: {swings[i]}" for i in sorted(swings))
        + f"; clean with a gentler one than the first: {sum(r.swing > 0 and r.outcome == 'feasible' for r in result.rows if r.swing is not None)}"
    )
    for reason, n in result.reasons.most_common(4):
        print(f"  refused {n}: {reason} …")
    worst: Counter[str] = Counter()
    for row in result.rows:
        if row.outcome == "exceeds limits":
            worst[f"{' '.join(row.reason.split()[:2])} ({_where(row)})"] += 1
    if worst:
        print("  worst limits: " + ", ".join(f"{k} {n}" for k, n in worst.most_common(6)))


def _where(row: object) -> str:
    """Where a census row's worst limit lies: inside a flight, or elsewhere (support, lift-off, touch-down)."""
    from core.census import CensusRow

    assert isinstance(row, CensusRow)
    match = re.search(r"at t = (\d+\.\d+) s$", row.reason)
    if match is None:
        return "position"
    t = float(match.group(1))
    flights = [ph for ph in plan_hop(row.params).phases if ph.kind == "flight"]
    return "in flight" if any(ph.t_start < t < ph.t_end for ph in flights) else "elsewhere"


def main(names: list[str], workers: int) -> None:
    """Run the census on each robot and print its table and time; then time the 10-hop design."""
    for name in names:
        r = robot.load(name)
        designs = grid_for(r)
        t0 = time.perf_counter()
        result = census(r, designs, workers=workers)
        print(
            f"{r.name}: census of {len(designs)} designs at 200 Hz in {time.perf_counter() - t0:.1f} s "
            f"with {workers} worker(s) (load average {os.getloadavg()[0]:.2f})",
            flush=True,
        )
        _table(result)
    r = robot.load("compliant_biped")
    params = design_params(r, "default").replace(hops=10)
    design_hop(params, r)
    times = []
    for _ in range(7):
        t0 = time.perf_counter()
        design_hop(params, r)
        times.append(time.perf_counter() - t0)
    print(
        f"design_hop, default preset, 10 hops at 1 kHz: median {1000 * statistics.median(times):.0f} ms, "
        f"best {1000 * min(times):.0f} ms (load average {os.getloadavg()[0]:.2f})"
    )


if __name__ == "__main__":
    args = sys.argv[1:]
    n = os.cpu_count() or 1
    if args[:1] == ["--workers"]:
        n, args = int(args[1]), args[2:]
    main(args or ["compliant_biped", "talos", "robot/g1/robot.toml"], n)
