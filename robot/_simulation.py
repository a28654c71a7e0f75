"""The optional ``[simulation]`` table of ``robot.toml``: what the elastic-robot simulator needs beyond the URDF.

Every field is optional; the defaults are :class:`SimulationSettings`' (documented there and in
``robot/compliant_biped/robot.toml``). Problems raise :class:`robot.errors.RobotDescriptionError`
naming the file, the field, the value and the bound.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from robot._toml_values import finite, short
from robot.errors import RobotDescriptionError

__all__ = ["SIMULATION_FIELDS", "SimulationSettings", "parse_simulation"]


@dataclass(frozen=True)
class SimulationSettings:
    """Physical parameters of the simulated robot that the URDF does not hold.

    Attributes:
        servo_kp: Position gain of the stiff servos on every joint that is not compliant [N m/rad].
        servo_kd: Their velocity gain [N m s/rad].
        torque_limits: Servo torque limit per joint name [N m]; a joint not listed uses its URDF effort limit.
            The springs are passive and not limited (the motor is an ideal position source).
        spring_damping: Viscous damping of every series spring, on the motor−link velocity [N m s/rad].
        rotor_inertia: Reflected rotor inertia of the servo joints (MuJoCo armature) [kg m²]; a spring joint's
            rotor sits on the motor side of the spring and does not load the link.
        foot_friction: Coulomb friction coefficient between the soles and the floor [-].
        contact_timeconst: Contact softness: time constant of MuJoCo's contact spring-damper [s].
        contact_dampratio: Damping ratio of that contact [-] (1: critically damped).
    """

    servo_kp: float = 3000.0
    servo_kd: float = 30.0
    torque_limits: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    spring_damping: float = 2.0
    rotor_inertia: float = 0.01
    foot_friction: float = 1.0
    contact_timeconst: float = 0.005
    contact_dampratio: float = 1.0


#: The scalar fields of ``[simulation]``: name → (unit, smallest allowed value, whether it may equal it).
SIMULATION_FIELDS: Mapping[str, tuple[str, float, bool]] = MappingProxyType(
    {
        "servo_kp": ("N m/rad", 0.0, False),
        "servo_kd": ("N m s/rad", 0.0, True),
        "spring_damping": ("N m s/rad", 0.0, True),
        "rotor_inertia": ("kg m²", 0.0, True),
        "foot_friction": ("-", 0.0, False),
        "contact_timeconst": ("s", 0.0, False),
        "contact_dampratio": ("-", 0.0, False),
    }
)


def _number(path: Path, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not finite(value):  # a huge TOML integer too
        raise RobotDescriptionError(f"{path}: field {key!r}: expected a finite number, got {short(value)}")
    return float(value)


def parse_simulation(path: Path, doc: Mapping[str, Any]) -> SimulationSettings:
    """Read the optional ``[simulation]`` table of a parsed ``robot.toml``.

    Args:
        path: The description file (for the messages).
        doc: The whole parsed TOML document.

    Raises:
        RobotDescriptionError: Unknown field, wrong type, or a value out of its bound.
    """
    table = doc.get("simulation", {})
    if not isinstance(table, dict):
        raise RobotDescriptionError(f"{path}: field 'simulation': expected a table, got {table!r}")
    valid = (*SIMULATION_FIELDS, "torque_limits")
    values: dict[str, Any] = {}
    for key, value in table.items():
        if key not in valid:
            raise RobotDescriptionError(f"{path}: field 'simulation.{key}': unknown; valid fields: {', '.join(valid)}")
        if key == "torque_limits":
            continue
        unit, bound, inclusive = SIMULATION_FIELDS[key]
        number = _number(path, f"simulation.{key}", value)
        if number < bound or (number == bound and not inclusive):
            relation = ">=" if inclusive else ">"
            raise RobotDescriptionError(
                f"{path}: field 'simulation.{key}': must be {relation} {bound:g} [{unit}], got {number:g}"
            )
        values[key] = number
    limits = table.get("torque_limits", {})
    if not isinstance(limits, dict):
        raise RobotDescriptionError(f"{path}: field 'simulation.torque_limits': expected a table, got {limits!r}")
    torque_limits = {}
    for joint, value in limits.items():
        number = _number(path, f"simulation.torque_limits.{joint}", value)
        if not number > 0.0:
            raise RobotDescriptionError(
                f"{path}: field 'simulation.torque_limits.{joint}': must be > 0 [N m], got {number:g}"
            )
        torque_limits[joint] = number
    return SimulationSettings(**values, torque_limits=MappingProxyType(torque_limits))
