"""The designs a robot starts from: the presets on it, with a default derived for a robot without ``[hop_preset]``.

Above the pipeline: the derived default is the first candidate that the whole pipeline finds clean.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from core.pipeline import LIMITS_RATE_HZ, Design, design_hop
from core.plan.params import HopParams, unique_keys
from core.plan.planner import plan_hop
from core.plan.presets import PRESETS, preset
from core.plan.robot_presets import for_robot
from core.resonance.model import resonance_frequencies
from robot.errors import HopDesignerError, InvalidParameter

if TYPE_CHECKING:
    from robot import Robot

__all__ = [
    "BELOW_RESONANCE_SHARES",
    "DERIVED_HEIGHTS",
    "DERIVED_KEYS",
    "DERIVED_STROKES",
    "MIN_APEX_SHARE",
    "SCREEN_RATES_HZ",
    "SMALL_STROKES",
    "derived_default",
    "design_params",
    "robot_presets",
]

#: A robot without ``[hop_preset]`` hops at one of these shares of its reachable CoM range above its lowest
#: height [-] ...
DERIVED_HEIGHTS = (0.7, 0.5)
#: ... with a stroke z0 − z_d of one of these shares of the range [-], in place, at its model δ₁ at that height;
#: the small strokes are tried only where no larger one comes out clean.
DERIVED_STROKES = (0.15, 0.3)
SMALL_STROKES = (0.05, 0.02)
#: The rates [Hz] at which a candidate must come out clean, in order: a quick screen, then the 1 kHz of ``check``
#: (a joint's speed can peak between the screen's samples).
SCREEN_RATES_HZ = (200.0, LIMITS_RATE_HZ)
#: Where no candidate is clean at the model's δ₁: the shares of the way from the least δ₁ whose support rebounds
#: to the model's at which the candidates are tried again, nearest the model's first [-] (:func:`_below_resonance`).
BELOW_RESONANCE_SHARES = (0.5, 0.25, 0.1)
#: The least flight a derived default shows: its apex at least this share of the reachable CoM range [-] (near
#: the least δ₁ whose support rebounds, a clean "hop" may rise a fraction of a millimetre: a tremor, not a hop).
MIN_APEX_SHARE = 0.01


def _candidates(robot: Robot) -> list[dict[str, Any]]:
    """The derived default's candidates, in order of preference (:func:`derived_default`)."""
    z_min, z_max = robot.reachable_com_z(0.0, 0.0)
    span = z_max - z_min
    heights: list[tuple[float, float]] = []
    for h in DERIVED_HEIGHTS:
        z0 = round(z_min + h * span, 4)  # to 0.1 mm: a reach of a few mm keeps its stroke
        try:
            delta_1 = float(resonance_frequencies(robot, z0=z0, com_x=0.0).delta1)
        except HopDesignerError:
            continue
        if math.isfinite(delta_1):  # NaN: the first mode is unstable there (the springs do not hold the posture)
            heights.append((z0, round(delta_1, 4)))
    pairs = [(z, d) for z in heights for d in DERIVED_STROKES] + [(z, d) for d in SMALL_STROKES for z in heights]
    return [
        {"z0": z0, "z_d": round(z0 - d * span, 4), "delta_1": delta_1, "v_m": 0.0, "x0": None, "hops": 3}
        for (z0, delta_1), d in pairs
    ]


def derived_default(robot: Robot) -> dict[str, Any]:
    """The default hop of a robot without ``[hop_preset]``, from its geometry and its model δ₁.

    With (z_min, z_max) the reachable CoM heights at x = 0, trunk upright, candidates z0 = z_min + h·(z_max −
    z_min) and z_d = z0 − d·(z_max − z_min) over :data:`DERIVED_HEIGHTS` × :data:`DERIVED_STROKES`, then the
    :data:`SMALL_STROKES` at each height, each at the model's δ₁ at its z0
    (:func:`core.resonance.resonance_frequencies`, feet clamped, the robot's springs), in place (v_m = 0,
    x0 derived: in place, the sole's centre), 3 hops, T_f derived: the first that the pipeline finds clean
    (:func:`core.pipeline.design_hop` at :data:`SCREEN_RATES_HZ`, last at 1 kHz as ``hop-designer check`` runs
    it) and whose apex is at least :data:`MIN_APEX_SHARE` of the range. Where none is, the same candidates below
    resonance (:func:`_below_resonance`): the first clean one,
    nearest the model's δ₁ first. Where none of those is clean either, the model-δ₁ candidate that comes closest
    at the first rate where it is not clean (:func:`_shortfall`: warnings only before a broken limit, then the
    smallest worst-limit ratio; ``check`` then says what binds); where none produces references, the first that
    plans; else the first candidate.
    """
    candidates = _candidates(robot)
    z_min, z_max = robot.reachable_com_z(0.0, 0.0)
    least_apex = MIN_APEX_SHARE * (z_max - z_min)
    clean, closest, planned = _search(candidates, robot, least_apex)
    if clean is not None:
        return clean
    for share in BELOW_RESONANCE_SHARES:
        lowered, _, _ = _search(_below_resonance(candidates, robot, share), robot, least_apex)
        if lowered is not None:
            return lowered
    if closest is not None:
        return closest
    return planned if planned is not None else (candidates or [{}])[0]


def _below_resonance(candidates: list[dict[str, Any]], robot: Robot, share: float) -> list[dict[str, Any]]:
    """The candidates at δ₁ = b + ``share``·(δ₁ − b), b = √(g/z_d)/2π [Hz] the least δ₁ whose support rebounds.

    The support's CoM accelerates by ω²·z − g (eq. 4-10): below b it cannot turn the fall at z_d, and the
    nearer δ₁ is to b, the gentler the support (a robot whose springs are stiff for its weight has a model δ₁
    far above b, several g in support). Candidates whose model δ₁ is not above b are left out.
    """
    lowered = []
    for values in candidates:
        least = math.sqrt(for_robot(HopParams.from_dict(values), robot).g / values["z_d"]) / (2.0 * math.pi)
        if values["delta_1"] > least:
            lowered.append({**values, "delta_1": round(least + share * (values["delta_1"] - least), 4)})
    return lowered


def _search(
    candidates: list[dict[str, Any]], robot: Robot, least_apex: float
) -> tuple[dict[str, Any] | None, dict[str, Any] | None, dict[str, Any] | None]:
    """The first clean candidate, the one that comes closest, the first that plans (each None where there is none).

    The closest is None where a clean one is found. A candidate whose flights rise less than ``least_apex`` [m]
    is passed over, clean or not (it still counts as planned), and so is never the closest either.
    """
    planned: dict[str, Any] | None = None
    closest: tuple[tuple[int, float], dict[str, Any]] | None = None
    for values in candidates:
        params = for_robot(HopParams.from_dict(values), robot)
        try:
            apex = plan_hop(params).derived.apex
            planned = values if planned is None else planned
            if apex < least_apex:
                continue
            unclean = next(
                (d for d in (design_hop(params, robot, rate) for rate in SCREEN_RATES_HZ) if not _clean(d)), None
            )
        except HopDesignerError:
            continue
        if unclean is None:
            return values, None, planned
        shortfall = _shortfall(unclean)
        if closest is None or shortfall < closest[0]:
            closest = (shortfall, values)
    return None, (None if closest is None else closest[1]), planned


def _clean(design: Design) -> bool:
    return design.verdict == "feasible" and not design.warnings


def _shortfall(design: Design) -> tuple[int, float]:
    """How far a design is from clean: (0, its warnings) without a broken limit, else (1, the worst ratio)."""
    if design.worst_limit is None:
        return (0, float(len(design.warnings)))
    return (1, design.worst_limit.ratio)


#: What the derived default sets: a design that gives all of these itself does not need it searched for.
DERIVED_KEYS = ("z0", "z_d", "delta_1", "v_m", "x0", "hops")


def robot_presets(robot: Robot, derive: bool = True) -> dict[str, Mapping[str, Any]]:
    """Return the presets as seen on ``robot``: its hop preset becomes its ``default``.

    A robot without ``[hop_preset]`` gets a default derived from its geometry and model δ₁
    (:func:`derived_default`); with ``derive`` False (nothing reads it) the paper robot's ``default`` stands in.
    """
    if robot.hop_preset:
        try:
            HopParams.from_dict(dict(robot.hop_preset), base=preset("default"))
        except InvalidParameter as error:
            raise InvalidParameter(f"{robot.description_path}: [hop_preset]: {error}") from None
    own = robot.hop_preset if robot.hop_preset or not derive else derived_default(robot)
    return {**PRESETS, "default": {**PRESETS["default"], **own}}


def design_params(
    robot: Robot,
    preset_name: str = "default",
    values: Mapping[str, Any] | None = None,
    assignments: Sequence[str] = (),
) -> HopParams:
    """Build the parameters of a design on ``robot``: preset, then file values, then ``KEY=VALUE`` assignments.

    The robot's mass and sole always come last (they are the robot's, not the user's).

    Args:
        robot: The robot.
        preset_name: A preset of :func:`robot_presets`.
        values: Parameter values (e.g. a JSON file's), on top of the preset.
        assignments: Command-line ``KEY=VALUE`` strings, on top of everything else.

    Raises:
        InvalidParameter: Unknown preset or key, a bad value (the message names it), or a key assigned twice.
    """
    assigned = unique_keys((HopParams.parse_assignment(a) for a in assignments), "{key} is set twice")
    needed = preset_name == "default" and not {*(values or {}), *assigned}.issuperset(DERIVED_KEYS)  # seconds
    params = preset(preset_name, extra=robot_presets(robot, derive=needed))
    if values:
        params = HopParams.from_dict(values, base=params)
    if assigned:
        params = HopParams.from_dict(assigned, base=params)
        _refuse_the_robots_own(assigned, params, robot)
    return for_robot(params, robot)


def _refuse_the_robots_own(assigned: Mapping[str, Any], params: HopParams, robot: Robot) -> None:
    """Refuse an assignment of the mass or the sole, which are the robot's (they would be replaced silently)."""
    if "mass" in assigned:
        raise InvalidParameter(
            f"mass = {params.mass:.4g} kg: the mass is the robot's, {robot.total_mass:.3f} kg from its URDF; "
            "it cannot be set here"
        )
    if "sole_x" in assigned:
        back, front = params.sole_x
        raise InvalidParameter(
            f"sole_x = ({back:.4g}, {front:.4g}) m: the sole is the robot's, ({robot.sole_x[0]:.3f}, "
            f"{robot.sole_x[1]:.3f}) m from its robot.toml; it cannot be set here"
        )
