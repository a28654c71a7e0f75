"""Singularity of the momentum matrix M (24): its condition number and the SingularPosture advice."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from core.samples import PHASES

if TYPE_CHECKING:
    from core.planner import HopPlan
    from core.sagittal import SagittalModel
    from core.samples import PlanSamples
    from robot import Robot

__all__ = ["SINGULAR_CONDITION", "SINGULAR_MARGIN", "condition_numbers", "singular_message"]

FloatArray = NDArray[np.float64]
#: Condition number of the unit-consistent M above which the posture counts as singular [-].
SINGULAR_CONDITION = 1.0e3
#: Margin below the CoM height where M turned singular in the advised bound on z0 [m].
SINGULAR_MARGIN = 2e-3


def condition_numbers(K: FloatArray, length: float) -> FloatArray:
    """Condition numbers (N,) of the paper's M (24) from the stacked K (N, 6, 6), in consistent units.

    M is the Schur complement of the sole rows of K: the momenta (P_x, P_z, L_y) of a leg motion with
    the sole held fixed. K comes from the unit-mass model (rows P/m, P/m, L_y/m); the last row is also
    divided by ``length`` [m], so that M maps [rad/s] to [m/s] and its condition number does not
    depend on the choice of units. Vectorised entry by entry over the samples: the eigenvalues of MᵀM
    in closed form (trigonometric solution of the symmetric 3×3 case), the smallest from det(M)².
    """
    k = K.reshape(-1, 36).T.copy()  # (36, N): entry (i, j) of every K in row 6i + j

    def e(i: int, j: int) -> FloatArray:
        return k[6 * i + j]

    # With the (PX, PZ, RY) root, J_b = [[1, 0, r_z], [0, 1, −r_x], [0, 0, 1]] (r: base to sole): its
    # inverse only subtracts the ω_y row, scaled, from the two velocity rows.
    solved = [
        [e(3 + r, 3 + c) - e(3 + r, 2) * e(5, 3 + c) if r < 2 else e(5, 3 + c) for c in range(3)] for r in range(3)
    ]
    M = [[e(i, 3 + c) - (e(i, 0) * solved[0][c] + e(i, 1) * solved[1][c] + e(i, 2) * solved[2][c]) for c in range(3)]
         for i in range(3)]  # fmt: skip
    M[2] = [m / length for m in M[2]]
    a = [[M[0][i] * M[0][j] + M[1][i] * M[1][j] + M[2][i] * M[2][j] for j in range(3)] for i in range(3)]  # MᵀM
    q = (a[0][0] + a[1][1] + a[2][2]) / 3.0
    d0, d1, d2 = a[0][0] - q, a[1][1] - q, a[2][2] - q
    a01, a02, a12 = a[0][1], a[0][2], a[1][2]
    p = np.sqrt(np.maximum(d0**2 + d1**2 + d2**2 + 2.0 * (a01**2 + a02**2 + a12**2), 0.0) / 6.0)
    det_shifted = d0 * (d1 * d2 - a12**2) - a01 * (a01 * d2 - a12 * a02) + a02 * (a01 * a12 - d1 * a02)
    det_m = (
        M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1])
        - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0])
        + M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.clip(det_shifted / (2.0 * p**3), -1.0, 1.0)
        phi = np.where(p > 0.0, np.arccos(r) / 3.0, 0.0)
        largest = q + 2.0 * p * np.cos(phi)
        middle = 3.0 * q - largest - (q + 2.0 * p * np.cos(phi + 2.0 * math.pi / 3.0))
        cond = np.sqrt(largest * largest * middle / det_m**2)  # √(λ_max/λ_min), λ_min = det(M)²/(λ_max·λ_mid)
    return np.where(np.isfinite(cond), cond, np.inf)


def singular_message(
    plan: HopPlan, robot: Robot, sm: SagittalModel, s: PlanSamples, Q: FloatArray, peak: float, k: int, first: int
) -> str:
    """The SingularPosture message: where, the posture, and which parameter to change (with a bound).

    ``first`` is the first singular sample, ``k`` the straightest knee up to it. The CoM height over
    the sole at ``first`` (at most the straight leg's, :meth:`robot.Robot.reachable_com_z`) is where
    M became singular: when only the start-up or landing overshoot reaches it, the advice is a shorter
    t_startup/t_landing; else z0, lowered by how far the hops' highest CoM exceeds it, plus a margin.
    """
    ankle, knee, hip = np.degrees(sm.q_sag(Q[k]))
    phase = PHASES[int(s.phase[first])]
    p = plan.params
    heights = s.com_z - s.foot_z
    posture = "the knee is (nearly) straight" if abs(knee) < 5.0 else "the leg is near a singular posture"
    where = (
        f"the momentum matrix M (24) is singular near t = {s.t[first]:.3f} s ({phase}): condition number up to "
        f"{peak:.3g} (limit {SINGULAR_CONDITION:.0e}), ankle {ankle:.1f}°, knee {knee:.1f}°, hip {hip:.1f}° (CoM z = "
        f"{heights[k]:.4f} m above the sole); {posture}: "
    )
    ramps = (s.phase == PHASES.index("startup")) | (s.phase == PHASES.index("landing"))
    top = max(float(np.max(heights[~ramps], initial=p.z0)), p.z0)  # the hops' highest CoM above the soles
    z_straight = robot.reachable_com_z(float(s.com_x[first] - s.foot_x[first]), 0.0)[1]
    z_singular = min(float(heights[first]), z_straight)
    if phase in ("startup", "landing") and heights[first] > p.z0 and top < z_singular:
        duration = "t_startup" if phase == "startup" else "t_landing"
        return where + (
            f"the CoM overshoots z0 = {p.z0:.4f} m by {1000 * (heights[first] - p.z0):.1f} mm in the {phase} (the hops "
            f"stay below {top:.4f} m): a shorter {duration} (now {getattr(p, duration):.3f} s) avoids it"
        )
    bound = p.z0 - (top - z_singular) - SINGULAR_MARGIN
    return where + (
        f"lower z0 below ≈{bound:.4f} m (now {p.z0:.4f} m: M is singular at a CoM height of {z_singular:.4f} m over the "
        f"sole, the straight leg at {z_straight:.4f} m, the hops rise to {top:.4f} m; margin "
        f"{1000 * SINGULAR_MARGIN:.0f} mm), or lower the flight apex through T_f"
    )
