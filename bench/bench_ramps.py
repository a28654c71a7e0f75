"""Sweep: do the derived start-up and landing ramps ever refuse a design on their own? (issue 10, item 1)

Run: ``.venv/bin/python bench/bench_ramps.py [N] [SEED]`` (default 600 draws, seed 1).
Draws N designs on the default geometry (z₀ 0.30-0.45 m, stroke 5-80 mm, δ₁ 0.85-4 Hz, v_m 0 or up to
0.1 m/s; those without a bottom, z_d ≤ 1.02·g/ω², are skipped), plans each, and prints how many plan, the
refusals by their first words, and for the planned ones whether every ramp keeps the CoM in [z_d, z₀], the
feet loaded and the ZMP on the sole. Also the time per plan.
"""

from __future__ import annotations

import sys
import time
from collections import Counter

import numpy as np

from core import PHASES, HopParams, InfeasibleHop, InvalidParameter, plan_hop

RAMPS = (PHASES.index("startup"), PHASES.index("landing"))


def _ramps_hold(plan: object, params: HopParams) -> bool:
    s = plan.sample(2000.0)  # type: ignore[attr-defined]
    ramp = np.isin(s.phase, RAMPS) & ~np.isnan(s.zmp_x)
    lowest, highest = plan.derived.z_d, params.z0  # type: ignore[attr-defined]
    z = s.com_z[ramp]
    foot = s.foot_x[ramp]
    zmp = s.zmp_x[ramp] - foot
    return bool(
        z.min() >= lowest - 1e-9
        and z.max() <= highest + 1e-9
        and np.all(s.grf_z[ramp] > 0.0)
        and np.all((zmp >= params.sole_x[0]) & (zmp <= params.sole_x[1]))
    )


def main(n: int = 600, seed: int = 1) -> None:
    rng = np.random.default_rng(seed)
    outcomes: Counter[str] = Counter()
    times = []
    for _ in range(n):
        z0, stroke, delta_1 = rng.uniform(0.3, 0.45), rng.uniform(0.005, 0.08), rng.uniform(0.85, 4.0)
        v_m = float(rng.choice([0.0, rng.uniform(0.0, 0.1)]))
        if z0 - stroke <= 1.02 * 9.81 / (2.0 * np.pi * delta_1) ** 2:
            continue
        params = HopParams(z0=z0, z_d=z0 - stroke, delta_1=delta_1, v_m=v_m)
        start = time.perf_counter()
        try:
            plan = plan_hop(params)
        except (InfeasibleHop, InvalidParameter) as error:
            outcomes["refused: " + " ".join(str(error).split()[:5])] += 1
            continue
        finally:
            times.append(time.perf_counter() - start)
        outcomes[
            "planned, ramps within [z_d, z0], loaded, ZMP on the sole"
            if _ramps_hold(plan, params)
            else "planned, a ramp breaks a property"
        ] += 1
    total = sum(outcomes.values())
    print(f"{total} designs with a bottom of {n} drawn (seed {seed}); plan_hop median {1000 * np.median(times):.1f} ms")
    for outcome, count in outcomes.most_common():
        print(f"  {count}: {outcome}")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
