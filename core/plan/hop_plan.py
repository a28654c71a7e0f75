"""The planner's results: the derived values, the per-hop summaries, the phase table and the plan itself."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from core.plan.params import HopParams
from core.plan.samples import PlanSamples, sample_plan
from core.plan.trajectory import PiecewiseTrajectory
from robot.errors import InvalidParameter

__all__ = ["Derived", "HopPlan", "HopSummary", "PhaseInfo"]


@dataclass(frozen=True)
class Derived:
    """The values the planner computes (eqs. 8, 10, 15-18 and T_f = 2|ż₀|/g).

    Attributes:
        omega: ω = 2π·δ₁ [rad/s].
        zdot0: Touch-down vertical speed, negative [m/s].
        T_s: Support period [s].
        T_f: Flight time [s].
        z_d: Lowest CoM height [m].
        delta_1: Resonance frequency [Hz].
        z_star: g/ω², the height below which the CoM has no bottom [m].
        apex: Flight apex above z₀ [m].
        t_mx_abs: Instant of minimum forward speed after touch-down, t_mx·T_s [s].
        x0: Hop 1's touch-down CoM x in the sole frame [m] (derived unless given: its ZMP at zmp_x).
        derive: Which parameter was derived.
        given: The given (ignored) value of the derived parameter.
        duration: Length of the whole motion [s].
        t_startup: Duration of the start-up [s] (derived unless given).
        t_landing: Duration of the landing ramp, after its support-dynamics part [s] (derived unless given).
        swing_height: Foot clearance at mid-flight [m] (derived unless given).
        swing_pickup: Share of the flight over which the soles are picked up, and set down [-] (derived unless
            given; the quintic lasts at least :data:`core.plan.phases.PICKUP_MIN`).
        startup_brake: The start-up's braking quintic [s] (:class:`core.plan.ramps.Ramp`); 0 for one quintic.
        landing_brake: The landing ramp's first quintic, the brake run backwards [s]; 0 for one quintic.
    """

    omega: float
    zdot0: float
    T_s: float
    T_f: float
    z_d: float
    delta_1: float
    z_star: float
    apex: float
    t_mx_abs: float
    x0: float
    derive: str
    given: float
    duration: float
    t_startup: float
    t_landing: float
    swing_height: float
    swing_pickup: float
    startup_brake: float = 0.0
    landing_brake: float = 0.0

    def ramp_text(self, name: str) -> str:
        """The ramp's line, e.g. "start-up 0.198 s (descent 0.177 s, brake 0.021 s)"; ``name``: "start-up" or "landing"."""
        if name == "start-up":
            total, brake = self.t_startup, self.startup_brake
            parts = f"descent {total - brake:.3f} s, brake {brake:.3f} s"
        else:
            total, brake = self.t_landing, self.landing_brake
            parts = f"out of the bottom {brake:.3f} s, to rest {total - brake:.3f} s"
        return f"{name} {total:.3f} s" if brake == 0.0 else f"{name} {total:.3f} s ({parts})"

    @property
    def note(self) -> str:
        """One line saying what was derived and that the design's own value of it is not used (a preset's or a user's)."""
        unit = {"T_f": "s", "z_d": "m", "delta_1": "Hz"}[self.derive]
        value = getattr(self, self.derive)
        return f"{self.derive} = {value:.4f} {unit} is derived; the design's {self.derive} = {self.given:.4f} {unit} is not used"


@dataclass(frozen=True)
class HopSummary:
    """One support phase (a hop's, or the landing's) in the world and in its sole frame.

    Attributes:
        index: Hop number, 1-based; ``hops + 1`` is the landing.
        kind: "support" or "landing".
        t_start: When the executed part starts [s] (hop 1: its bottom).
        t_end: When it ends: lift-off, or the bottom for the landing [s].
        foot_x: Foothold (sole centre) x in the world [m].
        x0: CoM x at (virtual, for hop 1) touch-down, in the sole frame [m].
        X_zmp_in_sole: The constant ZMP in the sole frame [m].
        X_zmp: The constant ZMP in the world [m].
        xdot0: Touch-down forward speed [m/s].
        xdot_liftoff: Forward speed at the end of the full phase [m/s].
        v_m: Average forward speed of the full phase [m/s].
    """

    index: int
    kind: str
    t_start: float
    t_end: float
    foot_x: float
    x0: float
    X_zmp_in_sole: float
    X_zmp: float
    xdot0: float
    xdot_liftoff: float
    v_m: float


@dataclass(frozen=True)
class PhaseInfo:
    """One row of the phase table: ``kind`` ∈ PHASES, start and end [s], hop index (1-based, 0 for none)."""

    kind: str
    t_start: float
    t_end: float
    hop: int


@dataclass(frozen=True)
class HopPlan:
    """A complete plan, evaluated analytically at any time.

    Attributes:
        params: The parameters it was planned from.
        derived: The derived values.
        hops: One summary per support phase (the hops, then the landing).
        phases: The phase table.
        trajectory: The piecewise analytic CoM and foot trajectory.
        warnings: Non-fatal findings (small ZMP margins, growing speed).
        L_y_knots: The designated pitch angular momentum about the CoM that sampling uses, as (time [s],
            L_y [kg·m²/s]) knots (linear between knots): the given ``params.L_y``, or the profile that
            :func:`core.refs.angular_momentum.design_angular_momentum` designed (:func:`core.plan.planner.with_L_y`).
    """

    params: HopParams
    derived: Derived
    hops: tuple[HopSummary, ...]
    phases: tuple[PhaseInfo, ...]
    trajectory: PiecewiseTrajectory
    warnings: tuple[str, ...]
    L_y_knots: tuple[tuple[float, float], ...] = ()
    _samples: dict[tuple[type, float], PlanSamples] = field(
        default_factory=dict, init=False, repr=False, compare=False, hash=False
    )

    def __getstate__(self) -> dict[str, object]:
        """The plan without its kept samples: a copy or an unpickled plan samples afresh (read-only again)."""
        return {**self.__dict__, "_samples": {}}

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)

    @property
    def duration(self) -> float:
        """Length of the whole motion [s]."""
        return self.trajectory.duration

    def sample(self, rate_hz: float = 1000.0) -> PlanSamples:
        """Sample the plan at a uniform rate from t = 0 to the end.

        Args:
            rate_hz: Samples per second [Hz].

        The samples (read-only arrays) are kept per rate: the pipeline's stages sample the same plan again.
        """
        key = (type(rate_hz), rate_hz)  # True is not 1.0 Hz (sample_plan refuses it)
        if key not in self._samples:
            self._samples[key] = sample_plan(self, rate_hz)
        return self._samples[key]

    def at(self, t: np.ndarray | float) -> PlanSamples:
        """Evaluate the plan at the given times [s] (any order).

        Raises:
            InvalidParameter: When a time lies outside [0, duration] or is not finite.
        """
        times = np.atleast_1d(np.asarray(t, dtype=float))
        bad = ~np.isfinite(times) | (times < 0.0) | (times > self.duration + 1e-9)
        if np.any(bad):
            raise InvalidParameter(f"t = {times[bad][0]:.4f} s lies outside the plan [0, {self.duration:.4f}] s")
        return sample_plan(self, None, times)
