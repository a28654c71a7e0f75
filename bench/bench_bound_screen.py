"""Check the census bound's screen (``core.census.SCREEN_BAND``) against the full 1 kHz pass on every design.

Run: ``.venv/bin/python bench/bench_bound_screen.py [ROBOT ...]`` (default: compliant_biped, talos,
robot/g1/robot.toml). For every planned design of the robot's census grid, the upright pass's fastest joint as a
share of its limit at the screen's rate and at the bound's; prints the range of their ratio, the band's designs,
the time of each pass, and every design where the screened bound differs from the full one (none expected).
"""

from __future__ import annotations

import sys
import time

import numpy as np

import robot
from core.census import BOUND_RATE_HZ, SCREEN_BAND, SCREEN_RATE_HZ, grid_for, upright_bound
from core.plan.planner import plan_hop
from core.reach import heights_within_reach
from core.refs.angular_momentum import sagittal_speed_limits, upright_support_speeds
from robot.errors import HopDesignerError


def main(names: list[str]) -> None:
    """Print, per robot, how the screen's shares relate to the bound's and where the two bounds differ."""
    for name in names:
        r = robot.load(name)
        limits = sagittal_speed_limits(r)
        shares, differ, times = [], [], [0.0, 0.0, 0.0]
        for params in grid_for(r):
            try:
                heights_within_reach(params, r)
                plan = plan_hop(params)
            except HopDesignerError:
                continue
            t0 = time.perf_counter()
            screen = float(np.max(upright_support_speeds(plan, r, SCREEN_RATE_HZ) / limits))
            t1 = time.perf_counter()
            full = float(np.max(upright_support_speeds(plan, r, BOUND_RATE_HZ) / limits))
            t2 = time.perf_counter()
            screened = upright_bound(plan, r)
            times = [times[0] + t1 - t0, times[1] + t2 - t1, times[2] + time.perf_counter() - t2]
            shares.append((screen, full))
            if screened != (full <= 1.0 + 1e-9):
                differ.append(f"z0 {params.z0}, z_d {params.z_d}, δ₁ {params.delta_1}, v_m {params.v_m}")
        s = np.array(shares)
        band = int(np.sum((s[:, 0] >= SCREEN_BAND[0]) & (s[:, 0] <= SCREEN_BAND[1])))
        ratio = s[:, 1] / s[:, 0]
        print(
            f"{r.name}: {len(s)} planned designs; full/screen share {ratio.min():.3f}-{ratio.max():.3f}; "
            f"{band} in the band {SCREEN_BAND}; passes {times[0]:.1f} s at {SCREEN_RATE_HZ:.0f} Hz, "
            f"{times[1]:.1f} s at {BOUND_RATE_HZ:.0f} Hz, screened {times[2]:.1f} s; "
            f"screened bound differs on {len(differ)}" + "".join(f"\n  {d}" for d in differ),
            flush=True,
        )


if __name__ == "__main__":
    main(sys.argv[1:] or ["compliant_biped", "talos", "robot/g1/robot.toml"])
