"""The design parameters of a hop, as a frozen, validated dataclass.

The six parameters of the paper (z₀, z_d, v_m, t_mx, T_f, δ₁) plus what the whole motion needs
(number of hops, which coupled parameter is derived, the start-up and landing, the robot's mass and
sole). Units are SI throughout: [m], [s], [Hz], [kg].
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import numbers
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, cast

from robot.errors import InvalidParameter

__all__ = [
    "DERIVABLE",
    "L_Y_MODES",
    "MAX_DESIGN_BYTES",
    "MAX_HOPS",
    "MAX_LY_KNOTS",
    "MAX_NESTING",
    "MAX_NUMBER_LENGTH",
    "MIN_FLIGHT",
    "MIN_TRANSITION",
    "OPTIONAL",
    "PARAMETER_BOUNDS",
    "PARAMETER_KEYS",
    "HopParams",
    "parse_real",
    "parse_whole",
    "read_design",
    "read_design_json",
    "unique_keys",
]

#: Most flight phases of one motion (a bound that keeps every plan and its 1 kHz references a few MB).
MAX_HOPS = 100

#: Shortest start-up and landing a user may give [s]: a guard on what is typed (a derived one follows from the stroke
#: and the limits, and is shorter only where the stroke is a few millimetres).
MIN_TRANSITION = 0.1
#: Shortest given flight time [s] (a derived one is the planner's).
MIN_FLIGHT = 0.005
#: Most knots of a designated L_y profile.
MAX_LY_KNOTS = 1000
#: Longest number spelling accepted on the command line, in design files and messages [characters].
MAX_NUMBER_LENGTH = 64
#: Largest design file (JSON) [bytes].
MAX_DESIGN_BYTES = 1_000_000
#: Deepest nesting of arrays and objects in a design file (L_y knots need 3).
MAX_NESTING = 8
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_WHOLE = re.compile(r"[+-]?[0-9]+")

#: The coupled parameters that the planner can compute from the other two.
DERIVABLE: tuple[str, ...] = ("T_f", "z_d", "delta_1")

Derive = Literal["T_f", "z_d", "delta_1"]
LyMode = Literal["upright", "given"]

#: How L_y is chosen: designed for an upright trunk, or the given knots (default none: L_y = 0).
L_Y_MODES: tuple[str, ...] = ("upright", "given")

#: Parameters whose None means "derived from the design" (the default of each but x0, whose default is 0; the
#: presets and the census derive it; zmp_x's None lets the pipeline choose); ``--set KEY=none`` asks for that.
OPTIONAL: tuple[str, ...] = ("x0", "zmp_x", "t_startup", "t_landing", "swing_height", "swing_pickup")


@dataclass(frozen=True)
class HopParams:
    """Parameters of a multi-hop motion.

    The vertical CoM follows z'' = ω²z − g in support with ω = 2π·δ₁ [rad/s]. The paper writes
    ω = δ₁ with δ₁ in Hz; taken literally that mixes units, so here δ₁ is a frequency in [Hz] and
    ω its angular frequency.

    Attributes:
        z0: CoM height at touch-down and lift-off, above the sole [m].
        z_d: Lowest CoM height in support [m].
        v_m: Average forward CoM speed over the first support phase [m/s].
        t_mx: Instant of minimum forward speed, as a fraction of the support period T_s (0 < t_mx < 1);
            the paper's absolute t_mx is ``t_mx * T_s`` [s].
        T_f: Flight time [s].
        delta_1: Base resonance frequency [Hz].
        hops: Number of flight phases (≥ 1).
        derive: The coupled parameter computed from the other two: "T_f", "z_d" or "delta_1".
            The given value of that parameter is ignored (the plan reports it as such).
        x0: CoM x in the first foothold's sole frame at the (virtual) touch-down of hop 1 [m] (the paper: "zero
            or a relatively small value" from rest; its experiment 0.005 m); None derives it so that hop 1's ZMP
            lies where every later hop's does, at ``zmp_x``, by default the sole's centre
            (:func:`core.plan.support.x0_for_zmp`; with t_mx = ½ the paper's cyclic x₀ = −x_d): the ``default``
            preset, a robot's own and the census do.
        g: Gravitational acceleration [m/s²].
        mass: Total robot mass [kg], for the ground reaction force.
        sole_x: Support polygon's x-range in the sole frame, (back, front) [m].
        zmp_margin: Distance to a sole edge below which the ZMP draws a warning [m].
        zmp_x: Planned ZMP x in the sole frame of hops 2..N and of the landing (unless the planner moves the
            landing's foothold on for the rest CoM), and of hop 1 where x0 is derived [m]; within the robot's
            sole less ``zmp_margin`` (the planner checks it on the robot's sole). None (the default): the
            sole's centre (the paper's cyclic x₀ = −x_d at t_mx = ½), unless :func:`core.pipeline.design_hop`
            finds the design clean only with the ZMP elsewhere (:data:`core.pipeline.ZMP_PLACES`).
        t_rest: Standing still before the start-up and after the landing [s].
        t_startup: Duration of the start-up from rest into the first support phase [s]; None (the default)
            derives it from the design (:func:`core.plan.ramps.ramp_duration`), a value overrides it.
        t_landing: Duration of the landing from the bottom of the last compression to rest [s]; None derives it.
        swing_height: Foot clearance at mid-flight [m]; None (the default) derives it from the flight's CoM
            rise (:data:`core.plan.ramps.CLEARANCE_RATIO` of the apex, or a gentler swing that the pipeline
            chooses from the robot's limits, :data:`core.plan.ramps.SWINGS`), a value overrides it.
        swing_pickup: Share of the flight over which the soles are picked up from rest, and set down, by a
            quintic [-], in (0, 0.5]; None (the default) derives it (:data:`core.plan.phases.PICKUP_SHARE`, or
            the pipeline's gentler choice), a value overrides it. At least :data:`core.plan.phases.PICKUP_MIN`.
        L_y: Designated pitch angular momentum about the CoM, as (time [s], L_y [kg·m²/s]) knots,
            linearly interpolated and held constant outside; empty means L_y = 0. Used with
            ``L_y_mode = "given"`` only.
        L_y_mode: "upright" (the default): the pipeline designs L_y so that the trunk stays upright
            (:mod:`core.refs.angular_momentum`); "given": the knots of ``L_y`` as they are (none: L_y = 0,
            the paper's literal choice).
    """

    z0: float = 0.405
    z_d: float = 0.36
    v_m: float = 0.0
    t_mx: float = 0.5
    T_f: float = 0.05
    delta_1: float = 0.845
    hops: int = 3
    derive: Derive = "T_f"
    x0: float | None = 0.0
    g: float = 9.81
    mass: float = 18.042
    sole_x: tuple[float, float] = (-0.085, 0.085)
    zmp_margin: float = 0.01
    zmp_x: float | None = None
    t_rest: float = 0.5
    t_startup: float | None = None
    t_landing: float | None = None
    swing_height: float | None = None
    swing_pickup: float | None = None
    L_y: tuple[tuple[float, float], ...] = field(default=())
    L_y_mode: LyMode = "upright"

    def __post_init__(self) -> None:
        """Validate types and ranges; raise :class:`InvalidParameter` naming the field."""
        for name in (
            "z0", "z_d", "v_m", "t_mx", "T_f", "delta_1", "x0", "g", "mass",
            "zmp_margin", "zmp_x", "t_rest", "t_startup", "t_landing", "swing_height", "swing_pickup",
        ):  # fmt: skip
            if name in OPTIONAL and getattr(self, name) is None:
                continue
            object.__setattr__(self, name, _real(name, getattr(self, name)))
        if isinstance(self.hops, bool) or not isinstance(self.hops, numbers.Integral):
            raise InvalidParameter(f"hops must be a whole number, got {self.hops!r}")
        object.__setattr__(self, "hops", int(self.hops))
        if not 1 <= self.hops <= MAX_HOPS:
            raise InvalidParameter(f"hops = {self.hops} must lie between 1 and {MAX_HOPS}")
        if self.derive not in DERIVABLE:
            raise InvalidParameter(f"derive = {self.derive!r} is not one of {', '.join(DERIVABLE)}")
        _positive("z0", self.z0, "m")
        _positive("z_d", self.z_d, "m", skip=self.derive == "z_d")
        _positive("delta_1", self.delta_1, "Hz", skip=self.derive == "delta_1")
        _positive("T_f", self.T_f, "s", skip=self.derive == "T_f")
        _positive("g", self.g, "m/s²")
        _positive("mass", self.mass, "kg")
        _positive("t_startup", self.t_startup, "s", skip=self.t_startup is None)
        _positive("t_landing", self.t_landing, "s", skip=self.t_landing is None)
        if self.derive != "T_f" and self.T_f < MIN_FLIGHT:
            raise InvalidParameter(f"T_f = {self.T_f:.4g} s is shorter than the shortest flight {MIN_FLIGHT:g} s")
        if self.swing_pickup is not None and not 0.0 < self.swing_pickup <= 0.5:
            raise InvalidParameter(
                f"swing_pickup = {self.swing_pickup:.3f} must lie in (0, 0.5] (a share of the flight: the pick-up "
                "and the set-down each take it)"
            )
        if not 0.0 < self.t_mx < 1.0:
            raise InvalidParameter(f"t_mx = {self.t_mx:.3f} must lie strictly between 0 and 1 (a fraction of T_s)")
        for name in ("t_rest", "swing_height", "zmp_margin"):
            if getattr(self, name) is not None and getattr(self, name) < 0.0:
                raise InvalidParameter(f"{name} = {getattr(self, name):.3f} must not be negative")
        for name, (lo, hi, unit) in PARAMETER_BOUNDS.items():
            derived = name == self.derive
            value = getattr(self, name)
            if not derived and value is not None and not lo <= value <= hi:
                raise InvalidParameter(f"{name} = {value:.4g} {unit} lies outside [{lo:g}, {hi:g}] {unit}")
        sole = tuple(self.sole_x) if isinstance(self.sole_x, tuple | list) else ()
        if len(sole) != 2:
            raise InvalidParameter(f"sole_x must be (back, front) [m], got {self.sole_x!r}")
        back, front = _real("sole_x[0]", sole[0]), _real("sole_x[1]", sole[1])
        if not back < front:
            raise InvalidParameter(f"sole_x = ({back:.3f}, {front:.3f}) m: the back edge must lie behind the front")
        if not -1.0 <= back < front <= 1.0:
            raise InvalidParameter(f"sole_x = ({back:.4g}, {front:.4g}) m lies outside [-1, 1] m")
        object.__setattr__(self, "sole_x", (back, front))
        if not isinstance(self.L_y, tuple | list) or not all(
            isinstance(k, tuple | list) and len(k) == 2 for k in self.L_y
        ):
            raise InvalidParameter(f"L_y must be a list of [time [s], L_y [kg·m²/s]] pairs, got {self.L_y!r}")
        if len(self.L_y) > MAX_LY_KNOTS:
            raise InvalidParameter(f"L_y has {len(self.L_y)} knots, more than {MAX_LY_KNOTS}")
        knots = tuple((_real("L_y time", k[0]), _real("L_y value", k[1])) for k in self.L_y)
        times = [k[0] for k in knots]
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise InvalidParameter(f"L_y knot times must increase strictly, got {times}")
        object.__setattr__(self, "L_y", knots)
        if self.L_y_mode not in L_Y_MODES:
            raise InvalidParameter(
                f"L_y_mode = {self.L_y_mode!r} is not one of {', '.join(L_Y_MODES)} (for the paper's L_y = 0, give L_y=0)"
            )
        if knots and self.L_y_mode != "given":
            raise InvalidParameter(
                "L_y knots are given while L_y_mode = 'upright' designs L_y itself; set L_y_mode=given to use them"
            )

    @property
    def sole_centre(self) -> float:
        """The support rectangle's centre in the sole frame [m]: where every hop's ZMP is placed by default."""
        return 0.5 * (self.sole_x[0] + self.sole_x[1])

    @property
    def zmp_in_sole(self) -> float:
        """Where the supports' ZMP is placed in the sole frame [m]: ``zmp_x``, else the sole's centre."""
        return self.sole_centre if self.zmp_x is None else self.zmp_x

    @property
    def stance_x(self) -> float:
        """CoM x in the sole frame at which the design's reach and model δ₁ are read [m].

        The given x0, else :attr:`zmp_in_sole`: a derived x0 puts hop 1's ZMP, and so the CoM where its forward
        speed is least, there.
        """
        return self.zmp_in_sole if self.x0 is None else self.x0

    @property
    def omega(self) -> float:
        """Angular resonance frequency ω = 2π·δ₁ [rad/s] (of the given δ₁)."""
        return 2.0 * math.pi * self.delta_1

    def replace(self, **changes: Any) -> HopParams:
        """Return a copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Return the parameters as JSON-ready plain values."""
        out = dataclasses.asdict(self)
        out["sole_x"] = list(self.sole_x)
        out["L_y"] = [list(k) for k in self.L_y]
        return out

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], base: HopParams | None = None) -> HopParams:
        """Build parameters from a mapping, on top of ``base`` (the defaults when None).

        Raises:
            InvalidParameter: On an unknown key (the valid keys are listed) or a bad value.
        """
        unknown = sorted(set(values) - set(PARAMETER_KEYS))
        if unknown:
            raise InvalidParameter(f"unknown parameter {', '.join(unknown)}; valid keys: {', '.join(PARAMETER_KEYS)}")
        changes = dict(values)
        if "sole_x" in changes and isinstance(changes["sole_x"], list):
            changes["sole_x"] = tuple(changes["sole_x"])
        if "L_y" in changes:
            changes.update(_zero_L_y(changes) if _is_number(changes["L_y"]) else {})
            try:
                changes["L_y"] = tuple(tuple(k) for k in changes["L_y"])
            except TypeError as error:
                raise InvalidParameter(f"L_y must be a list of [time, value] pairs, got {changes['L_y']!r}") from error
        for name in ("t_startup", "t_landing"):  # a user's value (the planner's own search may go lower)
            value = changes.get(name)
            if isinstance(value, int | float) and not isinstance(value, bool) and value < MIN_TRANSITION:
                raise InvalidParameter(
                    f"{name} = {value:.4g} s is shorter than {MIN_TRANSITION:g} s, the shortest start-up or landing "
                    f"that may be given; leave {name} unset ({name}=none) and it is derived from the stroke and the "
                    "limits (shorter only where the stroke is a few millimetres)"
                )
        return dataclasses.replace(base if base is not None else cls(), **changes)

    @classmethod
    def parse_assignment(cls, text: str) -> tuple[str, Any]:
        """Parse one ``KEY=VALUE`` of the command line into a key and a typed value.

        Raises:
            InvalidParameter: On a malformed assignment, an unknown key or a value of the wrong type.
        """
        key, sep, raw = text.partition("=")
        key, raw = key.strip(), raw.strip()
        if not sep or not key:
            raise InvalidParameter(f"expected KEY=VALUE, got {text!r}")
        if key not in PARAMETER_KEYS:
            raise InvalidParameter(f"unknown parameter {key}; valid keys: {', '.join(PARAMETER_KEYS)}")
        if key in ("derive", "L_y_mode"):
            return key, raw
        if key == "hops":
            return key, parse_whole(raw, "hops")
        if key in OPTIONAL and raw.lower() in ("none", "auto", "derived"):
            return key, None
        if key in ("sole_x", "L_y"):
            if len(raw) > 100 * MAX_NUMBER_LENGTH:
                raise InvalidParameter(f"{key} is {len(raw)} characters long, more than {100 * MAX_NUMBER_LENGTH}")
            try:
                return key, json.loads(raw, parse_int=lambda t: parse_whole(t, key), parse_constant=_no_constant)
            except (json.JSONDecodeError, RecursionError) as error:
                raise InvalidParameter(f"{key} must be JSON, got {raw[:40]!r}: {error}") from None
        return key, parse_real(raw, key)


#: Bounds (lowest, highest, unit) that no hop of a legged robot leaves: they keep every closed form finite (no
#: overflow, no underflow of ω²). Within them, the method's own conditions decide.
PARAMETER_BOUNDS: dict[str, tuple[float, float, str]] = {
    "z0": (0.0, 10.0, "m"),
    "z_d": (0.0, 10.0, "m"),
    "v_m": (-10.0, 10.0, "m/s"),
    "T_f": (0.0, 10.0, "s"),
    "delta_1": (0.01, 100.0, "Hz"),
    "x0": (-10.0, 10.0, "m"),
    "g": (0.1, 100.0, "m/s²"),
    "mass": (0.0, 1e4, "kg"),
    "zmp_margin": (0.0, 1.0, "m"),
    "zmp_x": (-1.0, 1.0, "m"),
    "t_rest": (0.0, 60.0, "s"),
    "t_startup": (0.0, 60.0, "s"),
    "t_landing": (0.0, 60.0, "s"),
    "swing_height": (0.0, 1.0, "m"),
}

#: Every parameter key, in declaration order.
PARAMETER_KEYS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(HopParams))


def _real(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidParameter(f"{name} must be a number, got {value!r}")
    try:
        number = float(cast(float, value))
    except OverflowError:  # a whole number beyond any float (a 400-digit integer in a robot.toml)
        raise InvalidParameter(
            f"{name} = {str(value)[:20]}… ({len(str(value))} digits) is not finite as a float"
        ) from None
    if not math.isfinite(number):
        raise InvalidParameter(f"{name} = {number} is not finite")
    return number


def _positive(name: str, value: float | None, unit: str, *, skip: bool = False) -> None:
    if not skip and value is not None and value <= 0.0:
        raise InvalidParameter(f"{name} = {value:.3f} {unit} must be positive")


def unique_keys(pairs: Iterable[tuple[str, Any]], twice: str = "{key!r} is given twice") -> dict[str, Any]:
    """The (key, value) pairs as a mapping, each key once: a design file's object, the command line's assignments.

    A key given twice is refused (a mapping would keep only its last value); ``twice`` words it ({key}).
    """
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise InvalidParameter(f"{twice.format(key=key)} ({out[key]!r}, then {value!r}): give it once")
        out[key] = value
    return out


def _no_constant(text: str) -> float:
    raise InvalidParameter(f"{text} is not a number JSON allows (give a finite decimal number)")


def _shown(text: str) -> str:
    return repr(text) if len(text) <= 40 else f"{text[:20]!r}... ({len(text)} characters)"


def parse_real(text: str, name: str) -> float:
    """Parse a decimal number as written in JSON or C (``0.4``, ``-1e-3``, ``.5``), nothing Python-only.

    ``0_4``, ``nan``, ``inf``, ``0x1p-2`` and spellings longer than :data:`MAX_NUMBER_LENGTH` are refused.

    Args:
        text: The spelling.
        name: What the number is, for the message.

    Raises:
        InvalidParameter: Naming the value and what is accepted.
    """
    text = text.strip()
    if len(text) > MAX_NUMBER_LENGTH:
        raise InvalidParameter(f"{name} = {_shown(text)} is longer than {MAX_NUMBER_LENGTH} characters")
    if text.lower().lstrip("+-") in ("nan", "inf", "infinity"):
        raise InvalidParameter(f"{name} = {text} is not a finite number")
    if not _NUMBER.fullmatch(text):
        raise InvalidParameter(f"{name} must be a decimal number such as 0.4 or 1e-3, got {_shown(text)}")
    value = float(text)
    if not math.isfinite(value):
        raise InvalidParameter(f"{name} = {text} is too large to be a finite number")
    return value


def parse_whole(text: str, name: str) -> int:
    """Parse a whole number of at most :data:`MAX_NUMBER_LENGTH` digits (no ``1_000``, no ``1.0``).

    Raises:
        InvalidParameter: Naming the value.
    """
    text = text.strip()
    if len(text) > MAX_NUMBER_LENGTH:
        raise InvalidParameter(f"{name} = {_shown(text)} is longer than {MAX_NUMBER_LENGTH} characters")
    if not _WHOLE.fullmatch(text):
        raise InvalidParameter(f"{name} must be a whole number, got {_shown(text)}")
    return int(text)


def _depth(value: object) -> int:
    """Nesting depth of parsed JSON (iterative, so any depth is measured without recursion)."""
    deepest, stack = 0, [(value, 0)]
    while stack:
        item, level = stack.pop()
        if isinstance(item, dict | list):
            deepest = max(deepest, level + 1)
            if deepest > MAX_NESTING:
                return deepest
            stack.extend((child, level + 1) for child in (item.values() if isinstance(item, dict) else item))
    return deepest


def read_design_json(content: bytes, source: str) -> dict[str, Any]:
    """The parameters of a design file (:func:`read_design`)."""
    return read_design(content, source)[0]


def read_design(content: bytes, source: str) -> tuple[dict[str, Any], Any]:
    """Parse a design file: JSON of the parameters, ``{"params": {...}}``, or an export's ``refs.json``.

    Returns the parameters, and of an export its whole refs.json (its ``robot``, ``rate_hz``, …; None for a
    design file).

    The JSON is UTF-8 (a BOM allowed); of a ``refs.json``, its ``parameters`` are read: the design it was made of.

    Bounded: at most :data:`MAX_DESIGN_BYTES` bytes and :data:`MAX_NESTING` levels; numbers as JSON
    spells them (``NaN``, ``Infinity`` refused), whole numbers of at most :data:`MAX_NUMBER_LENGTH` digits.

    Args:
        content: The file's bytes.
        source: The file's name, for the messages.

    Raises:
        InvalidParameter: Naming the file and what is wrong.
    """
    what = f"design file {source}" if source else "design file"
    if len(content) > MAX_DESIGN_BYTES:
        raise InvalidParameter(f"{what} is {len(content)} bytes, more than {MAX_DESIGN_BYTES} bytes")
    try:
        text = content.decode("utf-8-sig")
        data = json.loads(
            text,
            parse_int=lambda t: parse_whole(t, "a whole number"),
            parse_constant=_no_constant,
            object_pairs_hook=unique_keys,
        )
    except UnicodeDecodeError as error:
        raise InvalidParameter(f"{what} is not UTF-8 text: {error}") from None
    except json.JSONDecodeError as error:
        raise InvalidParameter(f"{what} is not valid JSON: {error}") from None
    except RecursionError:
        raise InvalidParameter(f"{what} nests deeper than {MAX_NESTING} levels") from None
    except InvalidParameter as error:
        raise InvalidParameter(f"design file {source}: {error}") from None
    if _depth(data) > MAX_NESTING:
        raise InvalidParameter(f"{what} nests deeper than {MAX_NESTING} levels")
    export = None
    if isinstance(data, dict) and "params" in data:
        data = data["params"]
    elif isinstance(data, dict) and data.get("format") == "hop-designer export" and "parameters" in data:
        export, data = data, data["parameters"]  # an export's refs.json: the design it was made from
    if not isinstance(data, dict):
        raise InvalidParameter(f"{what} must hold a JSON object of parameters, got {type(data).__name__}")
    return data, export


def _is_number(value: Any) -> bool:
    """A real number, numpy's too, not a bool (numpy's bool is no ``numbers.Real``)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _zero_L_y(changes: Mapping[str, Any]) -> dict[str, Any]:
    """``L_y = 0`` (a number, not knots): the paper's zero momentum, i.e. no knots with ``L_y_mode = "given"``.

    Raises:
        InvalidParameter: Another number (a constant L_y is not 0 at rest), or L_y_mode "upright" beside it.
    """
    value = changes["L_y"]
    if value != 0:
        raise InvalidParameter(
            f"L_y = {value!r} kg·m²/s: a constant L_y other than 0 is not 0 at rest, where the robot stands still; "
            "give L_y=0 (the paper's) or [time [s], L_y [kg·m²/s]] knots with L_y_mode=given"
        )
    if changes.get("L_y_mode") == "upright":  # another mode is refused by its own name
        raise InvalidParameter(
            f"L_y = 0 (the paper's) and L_y_mode = {changes['L_y_mode']!r}, which designs L_y itself: give one of them"
        )
    return {"L_y": (), "L_y_mode": changes.get("L_y_mode", "given")}
