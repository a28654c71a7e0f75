"""The census's clean designs on the elastic robot: how many hop as planned in the MuJoCo simulation.

Run: ``.venv/bin/python bench/bench_sim_census.py [--workers N] [--motor KIND ...] [ROBOT]`` (default: the
default robot, link references, then spring-aware ones; N: the machine's cores).

The census (:func:`core.census.census`, 200 Hz) picks the clean designs of the grid; each is designed again at the
servo rate (1 kHz, as exported) and its references simulated (:func:`core.dynamics.simulate_design`). A design
hops as planned where the robot flies as often as planned, does not fall, and no spring goes beyond its allowed
deflection. Prints the counts per outcome, then the designs that do not hop as planned: where the supports' ZMP
sits (the sole's centre, or the place the pipeline chose), the CoM's x at rest in the sole frame and its largest
departure from the plan.
"""

from __future__ import annotations

import argparse
import os
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor

import robot
from core import HopParams, design_hop
from core.census import census, grid_for
from core.dynamics import MOTOR_KINDS, simulate_design

_ROBOT: dict[str, robot.Robot] = {}


def _simulated(job: tuple[str, HopParams, str]) -> tuple[HopParams, str, str, str, bool]:
    """One design at 1 kHz on the elastic robot: its outcome, a detail of it, where it rests and departs, and
    whether the pipeline placed its ZMP off the sole's centre."""
    name, params, kind = job
    r = _ROBOT.setdefault(name, robot.load(name))
    design = design_hop(params, r, 1000.0)
    if design.verdict != "feasible":
        return params, "not clean at 1 kHz", design.verdict, "", False
    s = simulate_design(design, r, kind).summary
    placed = design.params.zmp_x is not None
    place = f"{design.params.zmp_x:+.4f} m" if design.params.zmp_x is not None else "centre"
    rest = float(design.plan.sample(1000.0).com_x[0])
    where = f"ZMP {place}, CoM at rest {rest:+.4f} m, departure {s.com_departure:.3f} m"
    if s.fell:
        return params, "fell", f"at {s.fall_time:.2f} s", where, placed
    if s.springs_beyond:  # the summary's own tests, as `simulate`'s exit status reads them
        return params, "a spring beyond its allowed deflection", ", ".join(s.springs_beyond), where, placed
    if not s.hops_as_planned:
        return params, f"{len(s.flights)} of {len(s.planned_flights)} flights", "", where, placed
    return params, "as planned", "", where, placed


def main(name: str, kinds: list[str], workers: int) -> None:
    """The census of ``name``, then its clean designs simulated with each of ``kinds`` of motor references."""
    r = robot.load(name)
    t0 = time.perf_counter()
    clean = [row.params for row in census(r, grid_for(r), workers=workers).rows if row.outcome == "feasible"]
    print(f"{r.name}: {len(clean)} clean designs in the census ({time.perf_counter() - t0:.1f} s)", flush=True)
    for kind in kinds:
        t0 = time.perf_counter()
        with ProcessPoolExecutor(workers) as pool:
            results = list(pool.map(_simulated, [(name, p, kind) for p in clean]))
        counts = Counter(outcome for _, outcome, _, _, _ in results)
        placed = Counter(outcome for _, outcome, _, _, off_centre in results if off_centre)
        print(
            f"  {kind} references ({time.perf_counter() - t0:.1f} s): "
            + ", ".join(f"{k} {n}" for k, n in counts.most_common())
        )
        print(
            "    of them with the ZMP placed off the sole's centre: "
            + ", ".join(f"{k} {n}" for k, n in placed.most_common())
        )
        for p, outcome, detail, where, _ in results:
            if outcome != "as planned":
                print(
                    f"    δ₁ {p.delta_1:.4f} Hz, z₀ {p.z0:.3f} m, z_d {p.z_d:.3f} m, v_m {p.v_m:.3f} m/s: {outcome}{' ' + detail if detail else ''} ({where})"
                )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("robot", nargs="?", default="compliant_biped", help="robot name or robot.toml path")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes (default: the cores)")
    parser.add_argument("--motor", action="append", choices=MOTOR_KINDS, help="motor references (default: all)")
    args = parser.parse_args()
    main(args.robot, args.motor or list(MOTOR_KINDS), args.workers)
