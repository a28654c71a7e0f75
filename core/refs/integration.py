"""The integration loops of the joint references (§III-D): momentum equation K(q)·v_red = h at each sample.

Two integrators, one Pinocchio evaluation per sample:

* ``"trapezoidal"``: the paper's open-loop eq. (29), with M_[k] evaluated at the Euler prediction
  (explicit trapezoidal rule). Its CoM and sole drift are reported, not corrected.
* ``"feedback"`` (default): a second-order predictor q̃_k = q_{k-1} + Δt(3/2 v_{k-1} − 1/2 v_{k-2}),
  then one Newton step on the CoM and sole position errors of q̃_k with the same matrix K
  (the L_y row has no position and keeps the predictor's value). Where the plan says the predictor
  cannot be accurate (in flight, where the soles swing fast, and just after a phase change, where the
  planned accelerations jump), one more Newton step comes first, so that v_k is solved at the
  converged q_k. Samples whose last Newton step was still large, or whose FK error is, are refined to
  convergence after the loop (none on the default preset). Nothing drifts.

Also the per-sample refinement to convergence and the forward kinematics of the results. The public
entry point is :func:`core.refs.joint_refs.compute_joint_references`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray
from scipy.linalg.lapack import dgesv

from core.refs.sagittal import SagittalModel, planar_kinematics

__all__ = ["evaluate", "forward_kinematics", "integrate", "refine", "standing_still"]

FloatArray = NDArray[np.float64]
_REFINE_ITERATIONS = 20
_CONVERGED = 1e-8  # [rad, m] last Newton step of a refined sample (it leaves an error ~1e-16 m)


def integrate(
    sm: SagittalModel, H: FloatArray, X: FloatArray, q0: FloatArray, dt: float, feedback: bool, extra: NDArray[np.bool_]
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, int]:
    """Integrate the momentum equation from q0; return Q, V (N, 6), K (N, 6, 6), |δ| (N,) and the samples done.

    Feedback, per sample: evaluate K and the measured targets at the prediction q̃_k; one solve with
    two right-hand sides gives u_k = K⁻¹(Δt/2·h_k) = Δt/2·v_k and y_k = K⁻¹(e_k + 3/2·Δt·h_k) = δ_k + 3·u_k,
    so that q_k = q̃_k + δ_k (one Newton step on the CoM and sole errors e_k; the L_y row has no
    position, e = 0) and q̃_{k+1} = q_k + Δt·(3/2·v_k − 1/2·v_{k−1}) = q̃_k + y_k − u_{k−1}
    (Adams-Bashforth). Where ``extra[k]`` (the plan's moving soles, and just after a phase change, where
    the predictor's error is far above the Newton step's reach), one more Newton step on the positions
    comes first, so that v_k is solved at the converged q_k. |δ| is the last Newton step of each sample
    (v_k was solved at q_k − δ_k); zero open loop.

    Trapezoidal (open loop): q̃_k = q_{k−1} + Δt·v_{k−1}, v_k at q̃_k, q_k = q_{k−1} + Δt/2·(v_{k−1} + v_k).
    """
    if feedback:
        return _feedback(sm, H, X, q0, dt, extra)
    return _trapezoidal(sm, H, q0, dt)


def _setup(
    sm: SagittalModel, q0: FloatArray, n: int
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Evaluate at q0; return live views into Pinocchio's data (momentum rows, CoM x-z, sole x-z), K (n, 6, 6), its halves."""
    model, data, fid = sm.model, sm.data, sm.sole_frames[0]
    pin.computeCentroidalMap(model, data, q0)
    pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
    # Live views into Pinocchio's data, refreshed by every later call.
    Ks = np.empty((n, 6, 6))
    return data.Ag[0:5:2], data.com[0][0:3:2], data.oMf[fid].translation[0:3:2], Ks, Ks[:, :3], Ks[:, 3:]


def _feedback(
    sm: SagittalModel, H: FloatArray, X: FloatArray, q0: FloatArray, dt: float, extra: NDArray[np.bool_]
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, int]:
    """The feedback integrator (see :func:`integrate`)."""
    model, data, fid = sm.model, sm.data, sm.sole_frames[0]
    n = H.shape[0]
    b = 0.5 * dt
    ccm, jacobian, lwa = pin.computeCentroidalMap, pin.getFrameJacobian, pin.LOCAL_WORLD_ALIGNED
    momentum_rows, com_xz, sole_xz, Ks, K_top, K_bottom = _setup(sm, q0, n)
    T = np.empty((n, 2, 6))  # per sample, the two right-hand sides (rows of the F-ordered (6, 2))
    np.multiply(H, b, out=T[:, 0])
    np.multiply(H, 3.0 * b, out=T[:, 1])
    T[:, 1] += X
    Q = np.empty((n + 1, 6))  # the predictions q̃_k, and one past the end
    Q[0] = q0
    u_prev, K_pre, r_pre, more = np.zeros(6), np.empty((6, 6)), np.zeros(6), extra.tolist()
    still = standing_still(H, X).tolist()
    rows = zip(
        Ks,
        K_top,
        K_bottom,
        T.transpose(0, 2, 1),
        T[:, 0],
        T[:, 1],
        T[:, 1, 0:2],
        T[:, 1, 3:5],
        Q[:-1],
        Q[1:],
        strict=True,
    )
    for k, (K, top, bottom, rhs, u, y, rhs_com, rhs_sole, q, q_next) in enumerate(rows):
        if still[k]:  # at rest since the last sample, which was too: the posture holds (no step, no speed)
            K[:], u[:], y[:], q_next[:] = Ks[k - 1], 0.0, 0.0, q
            u_prev = u
            continue
        if more[k]:
            ccm(model, data, q)
            K_pre[:3] = momentum_rows
            K_pre[3:] = jacobian(model, data, fid, lwa)[0:5:2]
            np.subtract(X[k, 0:2], com_xz, out=r_pre[0:2])
            np.subtract(X[k, 3:5], sole_xz, out=r_pre[3:5])
            _, _, step, info = dgesv(K_pre, r_pre)
            if info == 0:
                q += step
        ccm(model, data, q)
        top[:] = momentum_rows
        bottom[:] = jacobian(model, data, fid, lwa)[0:5:2]
        rhs_com -= com_xz
        rhs_sole -= sole_xz
        info = dgesv(K, rhs, 0, 1)[3]  # overwrite_b: the solution replaces rhs (in place)
        if info != 0:
            return Q[:n], T[:, 0] / b, Ks, np.zeros(n), k
        np.add(q, y, out=q_next)
        q_next -= u_prev
        u_prev = u
    V = T[:, 0] / b
    delta = T[:, 1] - 3.0 * T[:, 0]
    return Q[:n] + delta, V, Ks, np.abs(delta).max(axis=1), n


def standing_still(H: FloatArray, X: FloatArray) -> NDArray[np.bool_]:
    """(N,) samples whose targets stand still (zero velocities, the positions of the sample before) after two that did.

    There the feedback integrator's step is the previous posture to round-off (zero velocity, a Newton step of
    ~1e-17 on errors already converged): it is kept as it is instead (the rest phases, a third of a short motion).
    """
    n = H.shape[0]
    standing = np.zeros(n, dtype=bool)
    if n > 1:
        standing[1:] = np.all(H[1:] == 0.0, axis=1) & np.all(X[1:] == X[:-1], axis=1)
    still = np.zeros(n, dtype=bool)
    still[2:] = standing[2:] & standing[1:-1]
    return still


def _trapezoidal(
    sm: SagittalModel, H: FloatArray, q0: FloatArray, dt: float
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, int]:
    """The open-loop trapezoidal rule of eq. (29) (see :func:`integrate`)."""
    model, data, fid = sm.model, sm.data, sm.sole_frames[0]
    n = H.shape[0]
    b = 0.5 * dt
    ccm, jacobian, lwa = pin.computeCentroidalMap, pin.getFrameJacobian, pin.LOCAL_WORLD_ALIGNED
    momentum_rows, _, _, Ks, K_top, K_bottom = _setup(sm, q0, n)
    U = H * b  # solved in place: u_k = Δt/2·v_k
    P, Q = np.empty((n + 1, 6)), np.empty((n, 6))  # the Euler predictions q̃_k (one past the end), and q_k
    P[0] = Q[0] = q0
    u_prev = U[0]
    for k, (K, top, bottom, u, q, q_done, q_next) in enumerate(
        zip(Ks, K_top, K_bottom, U, P[:-1], Q, P[1:], strict=True)
    ):
        ccm(model, data, q)
        top[:] = momentum_rows
        bottom[:] = jacobian(model, data, fid, lwa)[0:5:2]
        info = dgesv(K, u, 0, 1)[3]  # overwrite_b: in place
        if info != 0:
            return Q, U / b, Ks, np.zeros(n), k
        if k:
            np.add(Q[k - 1], u_prev, out=q_done)  # q_k = q_{k−1} + Δt/2·(v_{k−1} + v_k)
            q_done += u
        np.add(q_done, u, out=q_next)  # q̃_{k+1} = q_k + Δt·v_k
        q_next += u
        u_prev = u
    return Q, U / b, Ks, np.zeros(n), n


def evaluate(sm: SagittalModel, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return K (6, 6) of the unit-mass sagittal model and the measured (com x, com z, 0, sole x, sole z, 0) [m] at q_red."""
    data, fid = sm.data, sm.sole_frames[0]
    pin.computeCentroidalMap(sm.model, data, q)
    K = np.empty((6, 6))
    K[:3] = data.Ag[0:5:2]
    K[3:] = pin.getFrameJacobian(sm.model, data, fid, pin.LOCAL_WORLD_ALIGNED)[0:5:2]
    measured = np.zeros(6)
    measured[0:2] = data.com[0][0:3:2]
    measured[3:5] = data.oMf[fid].translation[0:3:2]
    return K, measured


def refine(
    sm: SagittalModel, Q: FloatArray, V: FloatArray, H: FloatArray, X: FloatArray, rows: NDArray[np.intp]
) -> None:
    """Newton to convergence on the CoM and sole targets at each sample of ``rows``; update Q and V there."""
    model, data, fid = sm.model, sm.data, sm.sole_frames[0]
    ccm, jacobian, lwa = pin.computeCentroidalMap, pin.getFrameJacobian, pin.LOCAL_WORLD_ALIGNED
    ccm(model, data, Q[rows[0]])
    jacobian(model, data, fid, lwa)
    momentum_rows, com_xz, sole_xz = data.Ag[0:5:2], data.com[0][0:3:2], data.oMf[fid].translation[0:3:2]
    K, rhs = np.empty((6, 6)), np.zeros((2, 6))  # rhs: rows of the F-ordered (6, 2), solved in place
    for i in rows:
        q, h, x = Q[i].copy(), H[i], X[i]
        for _ in range(_REFINE_ITERATIONS):
            ccm(model, data, q)
            K[:3] = momentum_rows
            K[3:] = jacobian(model, data, fid, lwa)[0:5:2]
            rhs[0] = h
            np.subtract(x[0:2], com_xz, out=rhs[1, 0:2])
            np.subtract(x[3:5], sole_xz, out=rhs[1, 3:5])
            rhs[1, 2] = rhs[1, 5] = 0.0
            if dgesv(K, rhs.T, 0, 1)[3] != 0:
                break
            V[i] = rhs[0]
            q += rhs[1]
            if abs(rhs[1]).max() < _CONVERGED:
                break
        Q[i] = q


def forward_kinematics(
    sm: SagittalModel, Q: FloatArray, com: FloatArray, soles: FloatArray, rows: slice | NDArray[np.intp]
) -> None:
    """Fill com[k] (2,) and soles[k] (2, 2) (left, right sole) (x, z) [m] of Q[k] for k in ``rows``.

    Vectorised over the samples for a planar pitch chain (:func:`core.refs.sagittal.planar_kinematics`,
    checked against Pinocchio in the tests), else Pinocchio's forward kinematics per sample.
    """
    if sm.chain is not None:
        com[rows], soles[rows] = planar_kinematics(sm.chain, Q[rows])
        return
    model, data = sm.model, sm.model.createData()
    left, right = sm.sole_frames
    for k in np.arange(Q.shape[0])[rows]:
        pin.centerOfMass(model, data, Q[k])
        pin.updateFramePlacement(model, data, left)
        pin.updateFramePlacement(model, data, right)
        com[k] = data.com[0][0:3:2]
        soles[k, 0] = data.oMf[left].translation[0:3:2]
        soles[k, 1] = data.oMf[right].translation[0:3:2]
