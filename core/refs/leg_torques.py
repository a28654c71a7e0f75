"""The legs' joint torques of the sagittal model in support, and how they move with L̇_y.

The reduced model of :mod:`core.refs.sagittal` moves both legs in sync, its inertias per unit mass. Along a
motion (q, v) whose momentum equation K(q)·v = h holds, the accelerations follow from its time derivative,
K·a = ḣ − K̇·v (:func:`reduced_accelerations`); with the trunk's pitch held (the L_y row replaced by θ̇ = 0,
the upright pass of :mod:`core.refs.angular_momentum`) that row reads θ̈ = 0. With both soles flat on the
ground, the inverse dynamics (RNEA) τ_gen = M·a + b of the six coordinates then splits as

- the base's three rows (x, z, pitch): the contact wrench w of the soles, τ_gen,base = J_baseᵀ·w, J the sole's
  (x, z, pitch) Jacobian, which gives w (J_base is the base's own frame moved to the sole: invertible);
- the leg's three rows: the joints' torques, τ = τ_gen,leg − J_legᵀ·w, the sum of the two legs' (each sole
  carries half of w, :func:`core.dynamics.rigid.sole_wrenches`), so each leg's is m/2 of it per unit mass.

These are the true-dynamics check's torques of the leg's pitch joints (:mod:`core.dynamics.rigid`, the same
figures where the accelerations are the same). A change δl̇ of L_y/m's rate at the same (q, v) changes the
accelerations by δa = K⁻¹[:, 2]·δl̇ (the soles and the CoM keep theirs) and the torques by the same split of
M·δa = τ_gen(q, v, a + δa) − τ_gen(q, v, a): :func:`support_torques` returns that column too, for the trunk
program's torque rows.
"""

from __future__ import annotations

import threading
import weakref

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from core.refs.sagittal import SagittalModel, planar_rates

__all__ = ["inverse_dynamics", "reduced_accelerations", "support_torques"]

FloatArray = NDArray[np.float64]
#: Threads of the batched inverse dynamics [-], and its pools of model copies, one per model (the robot's own, as
#: :mod:`core.dynamics.rigid` reads it, and its sagittal model, as :func:`support_torques` does). One: a second
#: OpenMP thread saved no measurable time of a design (the 10-hop 1 kHz ``design_hop`` 211-212 ms best on one,
#: 205-214 ms on two) but spun between the batches, 7 s of CPU over the census's 240 designs in one process,
#: taken from the other process where the census (or the test suite) runs two: 16.8-19.8 s on one, 21.7-24.1 s
#: on two.
_THREADS = 1
_POOLS: weakref.WeakKeyDictionary[pin.Model, pin.ModelPool] = weakref.WeakKeyDictionary()
_POOL_LOCK = threading.Lock()


def _rates(sm: SagittalModel, Q: FloatArray, V: FloatArray) -> tuple[FloatArray, FloatArray]:
    """K (N, 6, 6) and the drift K̇·v (N, 6) of the momentum equation (rows p_x, p_z, L_y, sole x, z, pitch)."""
    if sm.chain is not None:
        return planar_rates(sm.chain, Q, V)
    model, data, fid = sm.model, sm.data, sm.sole_frames[0]
    ccm, jacobian, lwa = pin.computeCentroidalMap, pin.getFrameJacobian, pin.LOCAL_WORLD_ALIGNED
    drift, classical = pin.computeCentroidalMomentumTimeVariation, pin.getFrameClassicalAcceleration
    n = Q.shape[0]
    ccm(model, data, Q[0])
    momentum_rows = data.Ag[0:5:2]  # live view
    Ks, D, zero = np.empty((n, 6, 6)), np.empty((n, 6)), np.zeros(model.nv)
    for q, v, K, d in zip(Q, V, Ks, D, strict=True):
        ccm(model, data, q)
        K[:3] = momentum_rows
        K[3:] = jacobian(model, data, fid, lwa)[0:5:2]
        d[:3] = drift(model, data, q, v, zero).vector[0:5:2]  # needs the kinematics at (q, v, 0) ...
        d[3:] = classical(model, data, fid, lwa).vector[0:5:2]  # ... that this reads
    return Ks, D


def reduced_accelerations(
    sm: SagittalModel, Q: FloatArray, V: FloatArray, Hdot: FloatArray, pitch_held: bool = False
) -> FloatArray:
    """Reduced accelerations (N, 6) from K(q)·a = ḣ − K̇(q, v)·v.

    The time derivative of the momentum equation that the motion satisfies, so it holds across the phase
    boundaries where the planned accelerations jump (no differencing in time). K̇·v is the velocity-product
    (drift) term, exact from Pinocchio: the centroidal momentum's time variation at a = 0 (rows ḟ_x, ḟ_z, L̇_y)
    and the sole's classical acceleration at a = 0 (rows a_x, a_z, ω̇_y, world-aligned). For a planar pitch
    chain K and K̇·v come vectorised (:func:`core.refs.sagittal.planar_rates`), else from Pinocchio per sample.

    Args:
        sm: The sagittal model.
        Q: (N, 6) reduced positions.
        V: (N, 6) reduced velocities.
        Hdot: (N, 6) rates of the targets: CoM acceleration [m/s²], L̇_y/m [m²/s²] (ignored with
            ``pitch_held``), sole acceleration [m/s²], sole pitch acceleration [rad/s²].
        pitch_held: The base pitch's row instead of the L_y row: θ̈ = 0 (the upright pass).
    """
    return _accelerations(*_rates(sm, Q, V), Hdot, pitch_held)


def _accelerations(Ks: FloatArray, drift: FloatArray, Hdot: FloatArray, pitch_held: bool) -> FloatArray:
    """The accelerations (N, 6) of the system ``Ks``·a = ``Hdot`` − ``drift`` (its L_y row θ̈ = 0 with ``pitch_held``)."""
    rhs = Hdot - drift
    if pitch_held:
        Ks = Ks.copy()
        Ks[:, 2] = 0.0
        Ks[:, 2, 2] = 1.0
        rhs[:, 2] = 0.0
    return np.asarray(np.linalg.solve(Ks, rhs[..., None])[..., 0], dtype=np.float64)


def _l_y_column(Ks: FloatArray) -> FloatArray:
    """The accelerations (N, 6) per unit of L̇_y/m at the same (q, v): K⁻¹[:, 2], the CoM and soles unchanged."""
    unit = np.zeros((Ks.shape[0], 6, 1))
    unit[:, 2] = 1.0
    return np.asarray(np.linalg.solve(Ks, unit)[..., 0], dtype=np.float64)


def inverse_dynamics(model: pin.Model, q: FloatArray, v: FloatArray, a: FloatArray) -> FloatArray:
    """(N, nv) the generalized forces of RNEA per sample, batched in Pinocchio's C++ (:data:`_POOLS`).

    A pool's datas are shared: one batch at a time (the app designs from more than one thread).
    """
    tau = np.empty((model.nv, q.shape[0]), order="F")
    with _POOL_LOCK:
        pool = _POOLS.get(model)
        if pool is None:
            pool = _POOLS[model] = pin.ModelPool(model, _THREADS)
        pin.rneaInParallel(_THREADS, pool, np.asfortranarray(q.T), np.asfortranarray(v.T), np.asfortranarray(a.T), tau)
    return np.ascontiguousarray(tau.T)


def _leg_share(sm: SagittalModel, generalized: FloatArray, Ks: FloatArray) -> FloatArray:
    """Each leg's (ankle, knee, hip) torque (N, 3) [N·m] of reduced generalized forces per unit mass (N, 6)."""
    J = Ks[:, 3:6]  # the sole's (x, z, pitch) rows
    w = np.linalg.solve(np.transpose(J[:, :, :3], (0, 2, 1)), generalized[:, :3, None])
    joints = generalized[:, 3:] - np.matmul(np.transpose(J[:, :, 3:], (0, 2, 1)), w)[..., 0]
    order = [c - 3 for c in sm.sag_columns]
    return np.asarray(0.5 * sm.mass * joints[:, order], dtype=np.float64)


def support_torques(
    sm: SagittalModel, Q: FloatArray, V: FloatArray, Hdot: FloatArray, pitch_held: bool = False, column: bool = True
) -> tuple[FloatArray, FloatArray | None]:
    """Each leg's (ankle, knee, hip) torque with both soles on the ground, and its rate per unit of L̇_y/m.

    Args:
        sm: The sagittal model.
        Q: (N, 6) reduced positions of a motion whose soles are flat on the ground.
        V: (N, 6) its reduced velocities.
        Hdot: (N, 6) rates of the targets (:func:`reduced_accelerations`).
        pitch_held: The motion holds the base pitch (the upright pass), not a designated L_y.
        column: Whether to return the rate per unit of L̇_y/m too (else None).

    Returns:
        The torques (N, 3) [N·m] and their change per unit change of l̇ = L̇_y/m at the same (q, v)
        (N, 3) [N·m·s²/m²], in the order ankle, knee, hip.
    """
    Ks, drift = _rates(sm, Q, V)
    a = _accelerations(Ks, drift, Hdot, pitch_held)
    if not column:
        return _leg_share(sm, inverse_dynamics(sm.model, Q, V, a), Ks), None
    n = Q.shape[0]
    generalized = inverse_dynamics(sm.model, np.vstack((Q, Q)), np.vstack((V, V)), np.vstack((a, a + _l_y_column(Ks))))
    return _leg_share(sm, generalized[:n], Ks), _leg_share(sm, generalized[n:] - generalized[:n], Ks)
