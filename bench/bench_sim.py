# mypy: disable-error-code="misc"
# (viser declares GUI handles' value setter apart from the getter; mypy reads `handle.value = x` as read-only.)
"""Speed of the elastic-robot simulator: 10 s of hopping, and the app's release-to-simulated latency.

    .venv/bin/python bench/bench_sim.py [--repeat 5] [--app]

Prints the median and best wall time of :func:`core.dynamics.simulate` (model build, rollout in C, the
summary) for the ``default`` design with enough hops for 10 s of motion at the 0.5 ms step, the rollout
alone, and the cost per step. With ``--app``: a headless app with 5 hops; a slider change is released and the
time until the simulated status line of that design is shown is measured (settle time included).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import mujoco
import mujoco.rollout
import numpy as np

import robot
from core import design_hop, design_params
from core.dynamics import build_elastic_model, inputs_from_design, simulate
from core.dynamics.simulator import _controls, _initial_state, start_configuration


def bench_simulation(repeat: int) -> None:
    r = robot.load("compliant_biped")
    hops = 1
    while True:
        design = design_hop(design_params(r, "default", None, [f"hops={hops}"]), r)
        if design.refs.t[-1] >= 10.0:
            break
        hops += 1
    motors, planned = inputs_from_design(design, r)
    duration = float(design.refs.t[-1])
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = simulate(r, motors, planned)
        times.append(time.perf_counter() - t0)
    steps = round(duration / 0.0005) + 1
    print(f"default design, {hops} hops, {duration:.2f} s of motion, {steps} steps of 0.5 ms")
    print(f"  simulate (build, rollout, summary): median {statistics.median(times):.3f} s, best {min(times):.3f} s")
    print(f"  real-time factor (median): {duration / statistics.median(times):.1f}x")
    print(f"  {result.summary.line()}")
    em = build_elastic_model(r)
    q0 = start_configuration(r, motors.positions[0], planned.q_start)
    ctrl, _ = _controls(em, motors, np.arange(steps, dtype=float) * 0.0005)
    rollouts = []
    for _ in range(repeat):
        data, state0 = _initial_state(em, q0)
        t0 = time.perf_counter()
        mujoco.rollout.rollout(em.model, data, state0, ctrl)
        rollouts.append(time.perf_counter() - t0)
    best = min(rollouts)
    print(
        f"  rollout alone: median {statistics.median(rollouts):.3f} s, best {best:.3f} s ({1e6 * best / steps:.1f} µs per step)"
    )


def bench_app() -> None:
    import viser

    from app.server import App

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    app = App(server)
    try:
        app.controls.hops.value = 5
        assert app.wait_idle(30.0) and app.simulation.wait_idle(30.0)
        stored, shown = [], []
        for k in range(7):
            slider = app.controls.sliders["z_d"]
            t0 = time.perf_counter()
            slider.value = round(float(slider.value) + (0.002 if k % 2 == 0 else -0.002), 4)  # one change: a release
            while True:
                view, result = app.simulation.view, app.simulation.result
                if view is not None and result is not None and view.params.z_d == slider.value:
                    break
                time.sleep(0.002)
            stored.append(time.perf_counter() - t0)
            # The status line, the overlaid plots and the translucent robot are set under the same lock, then
            # flushed to the clients; the simulation worker is idle once that is done.
            assert app.simulation.wait_idle(30.0)
            assert app.simulation.line.content == result.summary.line()
            shown.append(time.perf_counter() - t0)
            app.wait_idle(30.0)
        print(
            f"app, 5 hops ({len(shown)} slider changes): slider change → simulation done: median "
            f"{statistics.median(stored):.3f} s, max {max(stored):.3f} s; → status, plots and 3D robot drawn and "
            f"flushed: median {statistics.median(shown):.3f} s, max {max(shown):.3f} s "
            f"(settle {app.worker._settle_s:.2f} s included)"
        )
    finally:
        app.stop()
        server.stop()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--app", action="store_true", help="also measure the app's release-to-simulated latency")
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}")
    bench_simulation(args.repeat)
    if args.app:
        bench_app()
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}")


if __name__ == "__main__":
    main()
