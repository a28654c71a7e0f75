"""Cost of joint references per 1 kHz sample, against a generic per-sample Newton IK with Pinocchio.

A 10-hop design (the default preset, hops = 10) on the default robot. The momentum method
(:func:`core.refs.joint_refs.compute_joint_references`, feedback and the paper's open-loop trapezoidal
rule) is timed end to end: plan sampling, integration, forward-kinematics accuracy check, condition
numbers, limit check and full configurations. The baseline solves, at every sample, the same six
targets (CoM x, z; sole x, z, pitch; base pitch, taken from the momentum references so that both
produce the same motion) by Newton iterations on the robot's full free-flyer model, warm-started from
the previous sample, until its CoM error is at least as small as the momentum method's; its joint
velocities come from one more Jacobian solve. Both are measured by forward kinematics afterwards.

Every timing is the best of ``--repeat`` runs.

Run: ``.venv/bin/python bench/bench_joint_refs.py [--hops 10] [--rate 1000] [--repeat 3]``
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from typing import TypeVar

import numpy as np
import pinocchio as pin

import robot
from core import plan_hop, preset
from core.plan.robot_presets import for_robot
from core.refs.joint_refs import compute_joint_references

T = TypeVar("T")


def _best(fn: Callable[[], T], repeat: int) -> tuple[float, T]:
    """Best wall time [s] of ``repeat`` calls of ``fn``, and its result."""
    best, out = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    assert out is not None
    return best, out


def newton_references(
    r: robot.Robot, targets: np.ndarray, rates: np.ndarray, q0: np.ndarray, tol: float
) -> tuple[np.ndarray, np.ndarray, int]:
    """Per-sample Newton IK on the full model; return q (N, nq), v (N, 6) reduced, iterations in all.

    A generic IK, fair and not wasteful: at each sample, warm-started from the previous sample's
    solution, Newton iterations on the six targets (CoM x, z; sole x, z, pitch; base pitch) over the six
    synchronized sagittal increments S of the full free-flyer model. Each iteration is one Pinocchio
    pass (``jacobianCenterOfMass``, which also fills the joint Jacobians and placements), the sole's
    placement and Jacobian, one 6×6 solve and ``pin.integrate``; it stops once every error is within
    ``tol`` (the momentum method's own CoM error), and the converged task Jacobian gives v by one more
    solve.
    """
    model, data = r.model, r.model.createData()
    S = np.zeros((model.nv, 6))  # increments: base local vx, vz, wy, then (ankle, knee, hip) in sync
    S[0, 0], S[2, 1], S[4, 2] = 1.0, 1.0, 1.0
    for leg in r.legs:
        for i, col in enumerate(leg.v_index):
            S[col, 3 + i] = leg.sign
    sole = r.legs[0].sole_frame_id
    pitch_row = np.zeros(model.nv)
    pitch_row[4] = 1.0  # the world pitch rate of a base pitched about y is its local y rate
    n = targets.shape[0]
    Q, V = np.empty((n, model.nq)), np.empty((n, 6))
    q, iterations = q0.copy(), 0

    def task(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        J_com = pin.jacobianCenterOfMass(model, data, q, False)  # also fills data.J, data.oMi
        pin.updateFramePlacement(model, data, sole)
        J_sole = pin.getFrameJacobian(model, data, sole, pin.LOCAL_WORLD_ALIGNED)
        R = data.oMf[sole].rotation
        base_R = data.oMi[1].rotation
        y = np.array(
            [
                data.com[0][0],
                data.com[0][2],
                data.oMf[sole].translation[0],
                data.oMf[sole].translation[2],
                np.arctan2(R[0, 2], R[2, 2]),
                np.arctan2(base_R[0, 2], base_R[2, 2]),
            ]
        )
        J = np.vstack((J_com[[0, 2]], J_sole[[0, 2, 4]], pitch_row))
        return y, J @ S

    for k in range(n):
        for _ in range(30):
            y, J = task(q)
            error = targets[k] - y
            if np.max(np.abs(error[:2])) <= tol and np.max(np.abs(error[2:])) <= tol:
                break
            q = pin.integrate(model, q, S @ np.linalg.solve(J, error))
            iterations += 1
        Q[k] = q
        V[k] = np.linalg.solve(J, rates[k])
    return Q, V, iterations


def main() -> None:
    """Run the benchmark and print both costs and their ratio."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hops", type=int, default=10)
    parser.add_argument("--rate", type=float, default=1000.0)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    r = robot.load("compliant_biped")
    plan = plan_hop(for_robot(preset("default").replace(hops=args.hops), r))
    n = len(plan.sample(args.rate))
    compute_joint_references(plan, r, args.rate)  # warm-up: builds and caches the sagittal model
    t_fb, refs = _best(lambda: compute_joint_references(plan, r, args.rate, "feedback"), args.repeat)
    t_tr, open_loop = _best(lambda: compute_joint_references(plan, r, args.rate, "trapezoidal"), args.repeat)
    print(f"design: default preset, {args.hops} hops, {plan.duration:.2f} s, {n} samples at {args.rate:g} Hz")
    print(
        f"momentum method, feedback:    {t_fb / n * 1e6:6.2f} µs/sample ({t_fb * 1e3:.1f} ms), CoM error max "
        f"{refs.com_error_max:.2e} m, support sole {refs.sole_error_max:.2e} m, refined samples {refs.refined_samples}"
    )
    print(
        f"momentum method, trapezoidal: {t_tr / n * 1e6:6.2f} µs/sample ({t_tr * 1e3:.1f} ms), drift: CoM "
        f"{open_loop.com_error_max:.2e} m, support sole {open_loop.sole_error_max:.2e} m"
    )

    s = plan.sample(args.rate)
    zeros = np.zeros(n)
    targets = np.column_stack((s.com_x, s.com_z, s.foot_x, s.foot_z, zeros, refs.base[:, 2]))
    rates = np.column_stack((s.com_vx, s.com_vz, s.foot_vx, s.foot_vz, zeros, refs.base_velocity[:, 2]))
    tol = max(refs.com_error_max, 1e-14)
    t_nw, (Q, _, iterations) = _best(lambda: newton_references(r, targets, rates, refs.q[0], tol), args.repeat)
    data = r.model.createData()
    com, sole = np.empty((n, 3)), np.empty((n, 3))
    for k, q in enumerate(Q):
        com[k] = pin.centerOfMass(r.model, data, q)
        sole[k] = pin.updateFramePlacement(r.model, data, r.legs[0].sole_frame_id).translation
    newton_error = float(np.max(np.hypot(com[:, 0] - s.com_x, com[:, 2] - s.com_z)))
    sole_error = np.hypot(sole[:, 0] - s.foot_x, sole[:, 2] - s.foot_z)
    newton_sole = float(sole_error[s.in_contact].max())
    print(
        f"Newton IK per sample (full model): {t_nw / n * 1e6:6.2f} µs/sample ({t_nw * 1e3:.1f} ms), "
        f"{iterations / n:.2f} iterations/sample, CoM error max {newton_error:.2e} m, support sole {newton_sole:.2e} m, "
        f"max |q_newton − q_momentum| {np.max(np.abs(Q[:, 7:] - refs.q[:, 7:])):.2e} rad"
    )
    print(f"speed-up of the momentum method over Newton IK: {t_nw / t_fb:.1f}×")
    print("load averages (1, 5, 15 min): " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))


if __name__ == "__main__":
    main()
