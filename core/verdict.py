"""What binds a design: the worst joint limit, the clearance of every flight and the trunk's pitch.

Plain values for the report, the command line and the GUI (:class:`core.pipeline.Design` carries them).
A design that breaks a joint position, speed or torque limit, or a spring's allowed deflection, is
"exceeds limits" with its worst ratio; otherwise "feasible" (no warning) or "feasible with warnings".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from core.refs.joint_limits import fastest_velocities

if TYPE_CHECKING:
    from core.dynamics.rigid import DynamicsCheck
    from core.plan.hop_plan import HopPlan
    from core.refs.joint_refs import JointReferences
    from robot import Robot

__all__ = [
    "VERDICTS",
    "FlightClearance",
    "TrunkPitch",
    "WorstLimit",
    "flight_clearances",
    "trunk_pitch",
    "worst_limit",
]

#: The verdicts, from best to worst.
VERDICTS: tuple[str, ...] = ("feasible", "feasible with warnings", "exceeds limits")


@dataclass(frozen=True)
class WorstLimit:
    """The limit a design exceeds most.

    Attributes:
        joint: Joint name.
        kind: "position", "speed", "torque" or "deflection".
        value: The largest magnitude the motion needs ([rad], [rad/s], [N m], [rad]); for a position, the
            value beyond the limit.
        limit: The limit (same unit; for a position, the bound it crosses).
        unit: "rad", "rad/s" or "N m".
        ratio: value / limit for speed, torque and deflection; for a position, 1 + excess / joint range [-].
        time: When [s].
    """

    joint: str
    kind: str
    value: float
    limit: float
    unit: str
    ratio: float
    time: float

    def __str__(self) -> str:
        if self.kind == "position":
            return (
                f"{self.joint} position {self.value:.3f} rad beyond its {self.limit:.3f} rad at t = {self.time:.3f} s"
            )
        # A spring's deflection: in degrees as the springs' line, and in rad (to 0.1, "0.1 of 0.1 rad" said nothing).
        if self.unit == "rad":
            amount = (
                f"{math.degrees(abs(self.value)):.2f}° of {math.degrees(self.limit):.2f}° "
                f"({abs(self.value):.3f} of {self.limit:.3f} rad)"
            )
        else:
            amount = f"{abs(self.value):.1f} of {self.limit:.1f} {self.unit}"
        return (
            f"{self.joint} {self.kind} {amount}, "
            f"{self.ratio:.{3 if self.ratio < 1.095 else 1}f}× at t = {self.time:.3f} s"  # 1.015×, not 1.0×
        )


@dataclass(frozen=True)
class FlightClearance:
    """How far the soles rise in one flight, against the CoM's rise.

    Attributes:
        hop: Flight number (1-based).
        clearance: Highest sole (lower of the two) above the lift-off foothold in that flight [m], by forward kinematics.
        com_rise: The CoM's rise above its lift-off height in that flight [m].
        ratio: clearance / com_rise [-] (inf without a rise).
    """

    hop: int
    clearance: float
    com_rise: float
    ratio: float


@dataclass(frozen=True)
class TrunkPitch:
    """The trunk (base) pitch of the references [deg].

    Attributes:
        support: (min, max) over the support phases, start-up and landing [deg].
        flight: (min, max) over the flights [deg] ((0, 0) without one).
        touchdowns: The pitch at every touch-down [deg].
    """

    support: tuple[float, float]
    flight: tuple[float, float]
    touchdowns: tuple[float, ...]

    @property
    def drift(self) -> float:
        """Spread of the touch-down pitches [deg] (0: the same at every touch-down)."""
        return float(np.ptp(self.touchdowns)) if self.touchdowns else 0.0


def _candidates(robot: Robot, refs: JointReferences, dyn: DynamicsCheck) -> list[WorstLimit]:
    names, t = tuple(robot.joint_names), refs.t
    out: list[WorstLimit] = []
    lower, upper = np.asarray(robot.lower, dtype=float), np.asarray(robot.upper, dtype=float)
    span = np.maximum(upper - lower, 1e-9)
    q = refs.joint_positions
    excess = np.maximum(lower - q, q - upper)
    speeds = fastest_velocities(t, q, refs.joint_velocities)  # a peak between two samples shows in the step
    for arrays, limits, kind, unit in (
        (speeds, robot.velocity_cap, "speed", "rad/s"),
        (dyn.joint_torques, robot.effort_cap, "torque", "N m"),
    ):
        ratio = np.abs(arrays) / limits
        k, j = np.unravel_index(int(np.argmax(ratio)), ratio.shape) if ratio.size else (0, 0)
        if ratio.size and ratio[k, j] > 1.0 + 1e-9:
            out.append(
                WorstLimit(names[j], kind, float(arrays[k, j]), float(limits[j]), unit, float(ratio[k, j]), float(t[k]))
            )
    if excess.size and np.max(excess) > 1e-9:
        k, j = np.unravel_index(int(np.argmax(excess / span)), excess.shape)
        bound = lower[j] if q[k, j] < lower[j] else upper[j]
        out.append(
            WorstLimit(
                names[j],
                "position",
                float(q[k, j]),
                float(bound),
                "rad",
                1.0 + float(excess[k, j] / span[j]),
                float(t[k]),
            )
        )
    for i, (name, peak, allowed) in enumerate(
        zip(dyn.compliant_names, dyn.max_abs_deflection, dyn.max_deflection_allowed, strict=True)
    ):
        if peak > allowed:
            k = int(np.argmax(np.abs(dyn.deflection[:, i])))
            out.append(
                WorstLimit(name, "deflection", float(peak), float(allowed), "rad", float(peak / allowed), float(t[k]))
            )
    return out


def worst_limit(robot: Robot, refs: JointReferences, dyn: DynamicsCheck) -> WorstLimit | None:
    """The limit exceeded by the largest ratio, or None when every joint stays within its limits."""
    found = _candidates(robot, refs, dyn)
    return max(found, key=lambda w: w.ratio) if found else None


def flight_clearances(plan: HopPlan, refs: JointReferences) -> tuple[FlightClearance, ...]:
    """The clearance of every flight, measured on the references (both sole frames by forward kinematics)."""
    s = plan.sample(refs.rate_hz)
    out = []
    for ph in (ph for ph in plan.phases if ph.kind == "flight"):
        rows = np.flatnonzero((s.t >= ph.t_start) & (s.t <= ph.t_end))
        if rows.size == 0:
            continue
        ground = float(s.foot_z[max(int(rows[0]) - 1, 0)])
        clearance = float(np.max(np.min(refs.soles[rows, :, 1], axis=1))) - ground
        rise = float(np.max(s.com_z[rows]) - s.com_z[rows[0]])
        out.append(FlightClearance(ph.hop, clearance, rise, clearance / rise if rise > 0.0 else float("inf")))
    return tuple(out)


def trunk_pitch(plan: HopPlan, refs: JointReferences) -> TrunkPitch:
    """The trunk pitch of the references in support and in flight, and at every touch-down [deg]."""
    pitch = np.degrees(refs.base[:, 2])
    contact = refs.in_contact
    s_t = refs.t
    touch = [ph.t_end for ph in plan.phases if ph.kind == "flight"]
    support = (float(np.min(pitch[contact])), float(np.max(pitch[contact]))) if contact.any() else (0.0, 0.0)
    flight = (float(np.min(pitch[~contact])), float(np.max(pitch[~contact]))) if (~contact).any() else (0.0, 0.0)
    return TrunkPitch(support, flight, tuple(float(x) for x in np.interp(touch, s_t, pitch)))  # at each instant
