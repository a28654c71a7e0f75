"""What the references ask of the robot, and what the elastic robot does with them.

The rigid true-dynamics check (:mod:`core.dynamics.rigid`): RNEA along the references gives the true ZMP
and GRF, the joint torques, the spring deflection −τ/K and the elastic energy. The simulator
(:mod:`core.dynamics.simulator` on the MuJoCo model of :mod:`core.dynamics.elastic_model`) plays motor
references (:mod:`core.dynamics.motor_refs`: the link references, or spring-aware ones θ_m = q + τ/K) on
the series-elastic robot and summarises the result against the plan (:mod:`core.dynamics.sim_summary`).
"""

from core.dynamics.elastic_model import ElasticModel, build_elastic_model
from core.dynamics.motor_refs import MOTOR_KINDS, MotorReferences, motor_references
from core.dynamics.rigid import DEFLECTION_CONVENTION, DynamicsCheck, check_dynamics, sole_wrenches
from core.dynamics.sim_inputs import inputs_from_design, inputs_from_export, simulate_design
from core.dynamics.sim_summary import PlannedMotion, SimulationSummary
from core.dynamics.simulator import SimulationResult, simulate

__all__ = [
    "DEFLECTION_CONVENTION",
    "MOTOR_KINDS",
    "DynamicsCheck",
    "ElasticModel",
    "MotorReferences",
    "PlannedMotion",
    "SimulationResult",
    "SimulationSummary",
    "build_elastic_model",
    "check_dynamics",
    "inputs_from_design",
    "inputs_from_export",
    "motor_references",
    "simulate",
    "simulate_design",
    "sole_wrenches",
]
