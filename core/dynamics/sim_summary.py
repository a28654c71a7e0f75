"""The summary of a simulated hop, against its plan: flights, clearance, springs, forces, slip, CoM, fall.

Everything is computed at every simulation step:

* a foot is on the ground while the floor pushes it up by more than 1 N; a **flight** is a stretch with
  neither foot on the ground, lasting at least :data:`MIN_FLIGHT` (shorter ones are contact chatter); a
  flight begins where the robot first left the ground: a touch shorter than :data:`MIN_CONTACT` just after
  that does not move its lift-off (a sole's edge brushing the floor: a few newtons for a step, which would
  otherwise move the lift-off by a millisecond or more depending on the step);
  the planned flights are the plan's flight phases;
* **clearance** of a flight: the highest the lowest sole corner of either foot gets during it [m];
* **ground forces** (peak and touch-down) are taken on the vertical ground force averaged over the contact's
  time constant (``contact_timeconst`` of the settings, 5 ms by default; a centred moving mean): the soft
  contact resolves nothing faster, and the impact's first steps, faster than that, are numerical (their height
  grows as the step shrinks, 290 → 298 → 305 → 308 N at 0.5 → 0.0625 ms on a bouncing hop, where the
  5 ms mean stays within 0.5 %); a force plate or a load cell low-passed at ~1/(2π·5 ms) ≈ 30 Hz reads the same;
* **touch-down force**: the largest (averaged) vertical ground force within :data:`TOUCHDOWN_WINDOW` after a
  touch-down;
* **slip**: the largest horizontal travel of a sole centre from where it was when that contact began [m];
* **CoM departure**: the largest distance of the simulated CoM (x, z) from the planned one [m];
* **fall**: the CoM below :data:`FALL_HEIGHT` × the lowest planned CoM height, or the root link tilted by
  more than :data:`FALL_TILT` from upright; the first such instant is the fall time.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from robot import Robot

__all__ = [
    "FALL_HEIGHT",
    "FALL_TILT",
    "MIN_CONTACT",
    "MIN_FLIGHT",
    "SUMMARY_UNITS",
    "TOUCHDOWN_WINDOW",
    "FullRate",
    "PlannedMotion",
    "SimulationSummary",
    "mean_force",
    "summarize",
]

FloatArray = NDArray[np.float64]
#: Shortest stretch without contact that counts as a flight [s].
MIN_FLIGHT = 0.01
#: A touch shorter than this just after a lift-off is a sole's edge brushing the floor, not a landing [s].
MIN_CONTACT = 0.002
#: Window after a touch-down in which its force peak is taken [s].
TOUCHDOWN_WINDOW = 0.1
#: The robot has fallen when its CoM is below this share of the lowest planned CoM height [-] ...
FALL_HEIGHT = 0.5
#: ... or its root link is tilted by more than this from upright [rad].
FALL_TILT = math.radians(45.0)

#: Units of the summary's fields, as written into sim.json.
SUMMARY_UNITS: dict[str, str] = {
    "timestep": "s", "planned_flights": "s (lift-off, touch-down)", "flights": "s (lift-off, touch-down)",
    "clearance": "m per simulated flight", "peak_deflection": "rad (|link − motor|) per spring",
    "max_deflection_allowed": "rad per spring", "stiffness": "N m/rad per spring", "peak_energy": "J (all springs)",
    "peak_grf": "N (vertical, both feet, mean over force_window)", "force_window": "s",
    "touchdown_forces": "N per simulated touch-down (mean over force_window)", "slip": "m",
    "com_departure": "m (|CoM x, z − planned|)", "com_departure_time": "s", "fall_time": "s",
    "final_com": "m (x, y, z)", "planned_final_com": "m (x, z)",
}  # fmt: skip


@dataclass(frozen=True)
class PlannedMotion:
    """What a simulation is compared against.

    Attributes:
        t: (N,) sample times [s].
        com: (N, 2) planned CoM (x, z) [m].
        in_contact: (N,) planned contact.
        q_start: (nq,) the planned configuration at t = 0 (Pinocchio), whose left sole pose the robot starts in.
    """

    t: FloatArray
    com: FloatArray
    in_contact: NDArray[np.bool_]
    q_start: FloatArray


@dataclass(frozen=True)
class FullRate:
    """Signals at every simulation step (internal to :func:`summarize`)."""

    t: FloatArray
    com: FloatArray
    contact: NDArray[np.bool_]
    grf_z: FloatArray
    corners: FloatArray
    deflection: FloatArray
    energy: FloatArray
    base_tilt: FloatArray


@dataclass(frozen=True)
class SimulationSummary:
    """The figures of one simulated motion (units: :data:`SUMMARY_UNITS`)."""

    motor_kind: str
    timestep: float
    planned_flights: tuple[tuple[float, float], ...]
    flights: tuple[tuple[float, float], ...]
    clearance: tuple[float, ...]
    compliant_names: tuple[str, ...]
    stiffness: tuple[float, ...]
    peak_deflection: tuple[float, ...]
    max_deflection_allowed: tuple[float, ...]
    peak_energy: float
    peak_grf: float
    force_window: float
    touchdown_forces: tuple[float, ...]
    slip: float
    com_departure: float
    com_departure_time: float
    fell: bool
    fall_time: float | None
    final_com: tuple[float, float, float]
    planned_final_com: tuple[float, float]

    @property
    def touchdown_force(self) -> float:
        """Largest touch-down force [N] (0 without a touch-down)."""
        return max(self.touchdown_forces, default=0.0)

    @property
    def drift(self) -> float:
        """Final CoM x minus the planned final CoM x [m] (negative: backwards)."""
        return self.final_com[0] - self.planned_final_com[0]

    @property
    def hops_as_planned(self) -> bool:
        """Whether the robot flew as many times as planned (0 of 3: it never left the ground; 8 for 3: it bounced)."""
        return len(self.flights) == len(self.planned_flights)

    @property
    def springs_beyond(self) -> tuple[str, ...]:
        """The springs whose peak deflection goes beyond their allowed deflection, in the robot's order."""
        pairs = zip(self.compliant_names, self.peak_deflection, self.max_deflection_allowed, strict=True)
        return tuple(name for name, peak, allowed in pairs if peak > allowed)

    def worst_spring(self) -> int:
        """Index of the spring closest to (or furthest beyond) its allowed deflection.

        Of springs equal to 1e-9 (a symmetric motion's left and right), the first in the robot's order.
        """
        ratios = np.array([p / a for p, a in zip(self.peak_deflection, self.max_deflection_allowed, strict=True)])
        if ratios.size == 0:
            return -1
        return int(np.argmax(ratios >= np.max(ratios) * (1.0 - 1e-9)))

    def line(self) -> str:
        """One line, e.g. "simulated: 3 of 3 flights, clearance 24 mm, l_ankle_pitch 9.8° of 11.45°, no fall".

        A worst spring beyond its allowed deflection says so ("(BEYOND its allowed deflection)"), as a fall does;
        motor references other than the link ones are named ("simulated (spring-aware motors): ...").
        """
        n, planned = len(self.flights), len(self.planned_flights)
        start = "simulated:" if self.motor_kind == "link" else f"simulated ({self.motor_kind} motors):"
        parts = [f"{start} {n} of {planned} flights" if n <= planned else f"{start} {n} flights for {planned}"]
        if self.clearance:
            parts.append(f"clearance {1000 * min(self.clearance):.0f}–{1000 * max(self.clearance):.0f} mm")
        k = self.worst_spring()
        if k >= 0:
            beyond = self.peak_deflection[k] > self.max_deflection_allowed[k]
            parts.append(
                f"{self.compliant_names[k]} {math.degrees(self.peak_deflection[k]):.1f}° of "
                f"{math.degrees(self.max_deflection_allowed[k]):.2f}°"
                + (" (BEYOND its allowed deflection)" if beyond else "")
            )
        parts.append(f"peak force {self.peak_grf:.0f} N")
        parts.append("no fall" if not self.fell else f"FELL at {self.fall_time:.2f} s")
        return ", ".join(parts)

    def report(self) -> str:
        """The summary as printed by ``hop-designer simulate``."""
        flights = ", ".join(f"{a:.3f}–{b:.3f}" for a, b in self.flights) or "none"
        planned = ", ".join(f"{a:.3f}–{b:.3f}" for a, b in self.planned_flights) or "none"
        springs = ", ".join(
            f"{name} {math.degrees(p):.2f}° of {math.degrees(a):.2f}°"
            for name, p, a in zip(self.compliant_names, self.peak_deflection, self.max_deflection_allowed, strict=True)
        )
        clearance = ", ".join(f"{1000 * c:.1f}" for c in self.clearance) or "none"
        touchdowns = ", ".join(f"{f:.0f}" for f in self.touchdown_forces) or "none"
        fall = "no fall" if not self.fell else f"FELL at t = {self.fall_time:.3f} s"
        return "\n".join(
            [
                f"simulated with {self.motor_kind} motor references, step {1000 * self.timestep:g} ms: {fall}",
                f"flights: {len(self.flights)} (planned {len(self.planned_flights)})",
                f"  simulated [s]: {flights}",
                f"  planned [s]:   {planned}",
                f"foot clearance per flight [mm]: {clearance}",
                f"springs (peak |deflection|): {springs}",
                f"peak elastic energy {self.peak_energy:.3f} J, peak ground force {self.peak_grf:.1f} N "
                f"({1000 * self.force_window:g} ms mean), "
                f"touch-down forces [N]: {touchdowns}",
                f"slip {1000 * self.slip:.1f} mm, CoM departure from the plan {1000 * self.com_departure:.1f} mm "
                f"(t = {self.com_departure_time:.3f} s), final CoM x {self.final_com[0]:+.4f} m "
                f"(planned {self.planned_final_com[0]:+.4f} m)",
            ]
        )

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary with the units (sim.json)."""
        out = asdict(self)
        out["touchdown_force"] = self.touchdown_force
        out["drift"] = self.drift
        out["line"] = self.line()
        out["units"] = {**SUMMARY_UNITS, "touchdown_force": "N", "drift": "m (final − planned CoM x)"}
        return out


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """(start, stop) index pairs of the True runs of ``mask`` (stop exclusive)."""
    padded = np.concatenate(([False], mask, [False]))
    edges = np.flatnonzero(padded[1:] != padded[:-1])
    return list(zip(edges[0::2].tolist(), edges[1::2].tolist(), strict=True))


def _flights(
    t: FloatArray, airborne: NDArray[np.bool_], min_duration: float, min_contact: float = 0.0
) -> list[tuple[int, int]]:
    """Index runs (start, stop) of ``airborne`` lasting ``min_duration`` [s].

    A flight starts where the robot first left the ground: an airborne stretch just before it, separated from
    it by a touch shorter than ``min_contact`` [s], is part of it (and a flight already counted there is this
    one's beginning, not a flight of its own).
    """
    runs = _runs(airborne)
    flights: list[tuple[int, int]] = []
    for i, (a, b) in enumerate(runs):
        if t[min(b, len(t) - 1)] - t[a] < min_duration:
            continue
        j = i
        while j > 0 and t[runs[j][0]] - t[runs[j - 1][1]] < min_contact:
            j -= 1
        while flights and flights[-1][0] >= runs[j][0]:
            flights.pop()
        flights.append((runs[j][0], b))
    return flights


def _slip(full: FullRate) -> float:
    worst = 0.0
    centre = np.mean(full.corners[:, :, :, 0:2], axis=2)  # (n, n_legs, 2)
    for leg in range(full.contact.shape[1]):
        for a, b in _runs(full.contact[:, leg]):
            travel = np.linalg.norm(centre[a:b, leg] - centre[a, leg], axis=1)
            worst = max(worst, float(np.max(travel)))
    return worst


def mean_force(grf_z: FloatArray, timestep: float, window: float) -> FloatArray:
    """``grf_z`` [N] averaged over ``window`` [s] (centred moving mean, the ends over the samples there)."""
    n = min(max(1, round(window / timestep)), len(grf_z))  # np.convolve's "same" is as long as the longer input
    if n <= 1:
        return grf_z
    ones = np.ones(n)
    return np.convolve(grf_z, ones, mode="same") / np.convolve(np.ones_like(grf_z), ones, mode="same")


def summarize(
    robot: Robot,
    full: FullRate,
    planned: PlannedMotion,
    motor_kind: str,
    timestep: float,
    stiffness: tuple[float, ...],
    force_window: float,
) -> SimulationSummary:
    """Summarise the full-rate signals of a simulation against ``planned`` (see the module docstring).

    ``force_window`` [s] is the averaging window of the ground forces (the contact's time constant).
    """
    t = full.t
    grf_z = mean_force(full.grf_z, timestep, force_window)
    flights = _flights(t, ~np.any(full.contact, axis=1), MIN_FLIGHT, MIN_CONTACT)
    planned_flights = _flights(planned.t, ~planned.in_contact, 0.0)
    lowest = np.min(full.corners[:, :, :, 2], axis=(1, 2))
    com_plan = np.column_stack([np.interp(t, planned.t, planned.com[:, i]) for i in range(2)])
    departure = np.linalg.norm(full.com[:, [0, 2]] - com_plan, axis=1)
    fallen = (full.com[:, 2] < FALL_HEIGHT * float(np.min(planned.com[:, 1]))) | (full.base_tilt > FALL_TILT)
    fall_index = int(np.argmax(fallen)) if fallen.any() else None
    window = round(TOUCHDOWN_WINDOW / timestep)
    peak = np.max(np.abs(full.deflection), axis=0) if full.deflection.size else np.zeros(0)
    k = int(np.argmax(departure))
    last = t[-1]
    return SimulationSummary(
        motor_kind=motor_kind,
        timestep=timestep,
        planned_flights=tuple(
            (float(planned.t[a]), float(planned.t[min(b, len(planned.t) - 1)])) for a, b in planned_flights
        ),
        flights=tuple((float(t[a]), float(t[b]) if b < len(t) else float(last)) for a, b in flights),
        clearance=tuple(float(np.max(lowest[a:b])) for a, b in flights),
        compliant_names=tuple(c.name for c in robot.compliant),
        stiffness=stiffness,
        peak_deflection=tuple(float(p) for p in peak),
        max_deflection_allowed=tuple(c.max_deflection for c in robot.compliant),
        peak_energy=float(np.max(np.sum(full.energy, axis=1), initial=0.0)),
        peak_grf=float(np.max(grf_z, initial=0.0)),
        force_window=force_window,
        touchdown_forces=tuple(float(np.max(grf_z[b : b + window])) for _, b in flights if b < len(t)),
        slip=_slip(full),
        com_departure=float(departure[k]),
        com_departure_time=float(t[k]),
        fell=fall_index is not None,
        fall_time=None if fall_index is None else float(t[fall_index]),
        final_com=(float(full.com[-1, 0]), float(full.com[-1, 1]), float(full.com[-1, 2])),
        planned_final_com=(float(planned.com[-1, 0]), float(planned.com[-1, 1])),
    )
