"""Joint references from the plan (§III-D, eqs. 19-29).

The sagittal model, the momentum solve and its integration, the legs' torques in support, and the checks of the
result (straight-knee singularity, joint limits).
"""

from core.refs.joint_limits import LimitViolation, find_limit_violations
from core.refs.joint_refs import METHODS, MIN_RATE_HZ, JointReferences, compute_joint_references
from core.refs.leg_torques import reduced_accelerations, support_torques
from core.refs.sagittal import SagittalModel, sagittal_model
from core.refs.singularity import SINGULAR_CONDITION, SINGULAR_MARGIN, condition_numbers

__all__ = [
    "METHODS",
    "MIN_RATE_HZ",
    "SINGULAR_CONDITION",
    "SINGULAR_MARGIN",
    "JointReferences",
    "LimitViolation",
    "SagittalModel",
    "compute_joint_references",
    "condition_numbers",
    "find_limit_violations",
    "reduced_accelerations",
    "sagittal_model",
    "support_torques",
]
