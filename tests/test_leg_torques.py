"""The sagittal model's support torques (core.refs.leg_torques), which the L_y program holds within the limits:
they are the full model's, and their column per unit of L̇_y is what the full model's RNEA says of that change."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
from test_dynamics import point_force_torques, robot_design

import robot
from core.dynamics.rigid import check_dynamics
from core.pipeline import design_hop
from core.plan.planner import HopPlan
from core.refs.joint_refs import JointReferences
from core.refs.leg_torques import reduced_accelerations, support_torques
from core.refs.sagittal import SagittalModel, sagittal_model, to_full_acceleration


def _motion(name: str) -> tuple[robot.Robot, HopPlan, JointReferences, np.ndarray, np.ndarray]:
    r, plan, rate = robot_design(name)
    design = design_hop(plan.params, r, rate)
    s = design.plan.sample(rate)
    zeros = np.zeros(len(s))
    h_dot = np.column_stack((s.com_ax, s.com_az, s.L_y_dot / sagittal_model(r).mass, s.foot_ax, s.foot_az, zeros))
    loaded = s.in_contact & (design.dynamics.grf_z_true > 1.0)
    return r, design.plan, design.refs, h_dot, loaded


def _pitch_columns(r: robot.Robot) -> list[list[int]]:
    names = list(r.joint_names)
    return [[names.index(j) for j in (leg.ankle_pitch, leg.knee_pitch, leg.hip_pitch)] for leg in r.legs]


@pytest.mark.parametrize("name", ["compliant_biped", "talos"])
@pytest.mark.parametrize("vectorised", [True, False])
def test_support_torques_are_the_true_dynamics_check_s_of_both_legs(name: str, vectorised: bool) -> None:
    r, plan, refs, h_dot, loaded = _motion(name)
    sm = sagittal_model(r)
    sm = sm if vectorised else dataclasses.replace(sm, chain=None)  # Pinocchio per sample
    tau, _ = support_torques(sm, refs.q_red[loaded], refs.v_red[loaded], h_dot[loaded], column=False)
    true = check_dynamics(plan, refs, r).joint_torques[loaded]
    assert loaded.sum() > 50 and np.abs(tau).max() > 5.0
    for leg, columns in zip(r.legs, _pitch_columns(r), strict=True):
        np.testing.assert_allclose(leg.sign * true[:, columns], sm.left_sign * tau, rtol=0.0, atol=1e-8)


def _full_torques(
    r: robot.Robot, sm: SagittalModel, refs: JointReferences, k: np.ndarray, a_red: np.ndarray
) -> np.ndarray:
    a = to_full_acceleration(refs.q_red[k], refs.v_red[k], a_red, r, sm)
    model, data = r.model, r.model.createData()
    rows = [
        point_force_torques(r, refs.q[i], pin.rnea(model, data, refs.q[i], refs.v[i], a[n])) for n, i in enumerate(k)
    ]
    return np.array(rows)


@pytest.mark.parametrize("name", ["compliant_biped", "talos"])
def test_the_column_is_the_full_model_s_change_for_a_change_of_l_y_dot(name: str) -> None:
    """The same (q, v), L̇_y/m raised by 0.5 m²/s²: the full model's RNEA (each sole half the force at its own ZMP,
    independent of core) changes each pitch joint's torque by 0.5 × the column."""
    r, _, refs, h_dot, loaded = _motion(name)
    sm = sagittal_model(r)
    k = np.flatnonzero(loaded)[::10]
    Q, V = refs.q_red[k], refs.v_red[k]
    _, column = support_torques(sm, Q, V, h_dot[k])
    raised = h_dot[k].copy()
    raised[:, 2] += 0.5
    before = _full_torques(r, sm, refs, k, reduced_accelerations(sm, Q, V, h_dot[k]))
    after = _full_torques(r, sm, refs, k, reduced_accelerations(sm, Q, V, raised))
    assert column is not None and np.abs(column).min() > 0.1  # every joint feels it
    for leg, columns in zip(r.legs, _pitch_columns(r), strict=True):
        change = leg.sign * (after - before)[:, columns]
        np.testing.assert_allclose(change, sm.left_sign * 0.5 * column, rtol=1e-6, atol=1e-8)


def test_with_the_pitch_held_the_trunk_does_not_turn_and_the_targets_are_kept() -> None:
    r, _, refs, h_dot, loaded = _motion("compliant_biped")
    sm = sagittal_model(r)
    Q, V = refs.q_red[loaded], refs.v_red[loaded]
    held = reduced_accelerations(sm, Q, V, h_dot[loaded], pitch_held=True)
    free = reduced_accelerations(sm, Q, V, h_dot[loaded])
    np.testing.assert_allclose(held[:, 2], 0.0, atol=1e-12)
    assert np.abs(free[:, 2]).max() > 1.0  # the designed L_y does turn it
    from core.refs.sagittal import planar_rates

    assert sm.chain is not None
    K, drift = planar_rates(sm.chain, Q, V)
    kept = [0, 1, 3, 4, 5]  # CoM and sole rows
    np.testing.assert_allclose(
        np.einsum("nij,nj->ni", K, held)[:, kept] + drift[:, kept], h_dot[loaded][:, kept], atol=1e-9
    )


_THREADS_SCRIPT = """
import os
import numpy as np
import pinocchio as pin
import robot
from core.refs.leg_torques import inverse_dynamics

r = robot.load("compliant_biped")
model = r.model
before = len(os.listdir("/proc/self/task"))
q = np.tile(pin.neutral(model), (4000, 1))
v = np.zeros((4000, model.nv))
tau = inverse_dynamics(model, q, v, v)
expected = pin.rnea(model, model.createData(), q[0], v[0], v[0])
print(before, len(os.listdir("/proc/self/task")), float(np.max(np.abs(tau - expected))))
"""


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="counts threads in /proc (Linux)")
def test_the_batched_inverse_dynamics_starts_no_thread() -> None:
    """A second OpenMP thread spun between the batches and took the other process's core where two run (the
    census's workers, the test suite's): the batched RNEA runs in the calling thread, and gives RNEA's torques."""
    out = subprocess.run(
        [sys.executable, "-c", _THREADS_SCRIPT], capture_output=True, text=True, check=True, timeout=120
    ).stdout.split()
    before, after, error = int(out[0]), int(out[1]), float(out[2])
    assert after == before
    assert error < 1e-9
