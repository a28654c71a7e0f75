"""What the references ask of the robot.

The rigid true-dynamics check: RNEA along the references gives the true ZMP and GRF, the joint torques, the
spring deflection −τ/K and the elastic energy.
"""

from core.dynamics.rigid import DEFLECTION_CONVENTION, DynamicsCheck, check_dynamics, sole_wrenches

__all__ = ["DEFLECTION_CONVENTION", "DynamicsCheck", "check_dynamics", "sole_wrenches"]
