"""Robot descriptions and their loader: the paper's compliant biped, and any biped through a robot.toml.

>>> import robot
>>> r = robot.load("compliant_biped")
>>> q_sag = r.inverse_kinematics(com_x=0.0, com_z=0.36)
"""

from robot._load import DEFAULT_ROBOT as DEFAULT_ROBOT
from robot._load import available_robots as available_robots
from robot._load import load as load
from robot._load import resolve_description as resolve_description
from robot._report import report as report
from robot._robot import CompliantJoint as CompliantJoint
from robot._robot import Leg as Leg
from robot._robot import Robot as Robot
from robot._robot import SagittalJoint as SagittalJoint
from robot._simulation import SimulationSettings as SimulationSettings

__all__ = [
    "DEFAULT_ROBOT",
    "CompliantJoint",
    "Leg",
    "Robot",
    "SagittalJoint",
    "SimulationSettings",
    "available_robots",
    "load",
    "report",
    "resolve_description",
]
