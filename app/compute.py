"""What the GUI shows of one design, computed by core/ (no physics here): plan, samples, references, dynamics."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from core import HopParams, HopPlan, PlanSamples, plan_hop

__all__ = ["FULL_RATE_HZ", "PREVIEW_RATE_HZ", "DesignView", "compute_view"]

#: Rate of the references on release and for export [Hz].
FULL_RATE_HZ = 1000.0
#: Rate while a slider is being dragged [Hz].
PREVIEW_RATE_HZ = 100.0


@dataclass(frozen=True)
class DesignView:
    """One computed design, ready to draw.

    Attributes:
        params: The parameters.
        plan: The planner's result.
        samples: The plan sampled at ``rate_hz``.
        rate_hz: Sample rate of ``samples`` and ``refs`` [Hz].
        final: Whether this is the full-rate computation (else a drag preview).
        refs: Joint references (``core.joint_refs``), or None when not available.
        dynamics: True-dynamics check (``core.dynamics``), or None.
        warnings: Non-fatal findings of the planner and the checks.
        extra: Other derived figures by name, e.g. touch-down force [N].
        extra_arrays: Per-sample arrays by name, aligned with ``samples``: "q_sagittal" (N, 3) [rad],
            "deflection_max" (N,) [rad], "elastic_energy" (N,) [J].
    """

    params: HopParams
    plan: HopPlan
    samples: PlanSamples
    rate_hz: float
    final: bool
    refs: Any = None
    dynamics: Any = None
    warnings: tuple[str, ...] = ()
    extra: dict[str, float] = field(default_factory=dict)
    extra_arrays: dict[str, NDArray[np.float64]] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Length of the motion [s]."""
        return float(self.plan.duration)

    def index_at(self, t: float) -> int:
        """Sample index nearest to time ``t`` [s], clipped to the motion."""
        n = len(self.samples)
        return int(min(max(round(t * self.rate_hz), 0), n - 1))


def compute_view(params: HopParams, robot: Any, rate_hz: float, final: bool) -> DesignView:
    """Plan ``params`` on ``robot`` and sample it at ``rate_hz`` [Hz].

    Raises:
        HopDesignerError: When the design is infeasible or its references cannot be computed.
    """
    plan = plan_hop(params)
    samples = plan.sample(rate_hz)
    extra = {"touchdown_force": float(np.max(samples.grf_z)) if len(samples) else math.nan}
    return DesignView(params, plan, samples, rate_hz, final, warnings=tuple(plan.warnings), extra=extra)
