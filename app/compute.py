"""What the GUI shows of one design, computed by core/ (no physics here): plan, samples, references, dynamics."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from core import HopParams, HopPlan, PlanSamples
from core.dynamics.rigid import DynamicsCheck
from core.export import render_design
from core.pipeline import LIMITS_RATE_HZ, Design, design_hop
from core.refs.joint_refs import JointReferences

__all__ = ["FULL_RATE_HZ", "PREVIEW_RATE_HZ", "DesignView", "compute_view", "export_files"]

#: Rate of the references on release and for export [Hz]: the servo units' (the command line's default).
FULL_RATE_HZ = LIMITS_RATE_HZ
#: Rate while a slider is being dragged [Hz]: above the 30 fps of the animation, and a 5-hop design in ~20 ms.
PREVIEW_RATE_HZ = 50.0


@dataclass(frozen=True)
class DesignView:
    """One computed design, ready to draw.

    Attributes:
        design: The pipeline's result (plan, joint references, true dynamics, warnings).
        samples: The plan sampled at ``rate_hz`` (the references' time grid).
        rate_hz: Sample rate of ``samples`` and of the references [Hz].
        final: Whether this is the full-rate computation (else a drag preview).
        extra: Derived figures by name: "touchdown_force" [N], "max_deflection" [rad],
            "elastic_energy" [J] (largest total over the motion).
        extra_arrays: Per-sample arrays aligned with ``samples``: "q_sagittal" (N, 3) [rad],
            "deflection_max" (N,) [rad] (largest |deflection| of the springs), "elastic_energy" (N,) [J] (total).
    """

    design: Design
    samples: PlanSamples
    rate_hz: float
    final: bool
    extra: Mapping[str, float] = field(default_factory=lambda: MappingProxyType({}))
    extra_arrays: Mapping[str, NDArray[np.float64]] = field(default_factory=lambda: MappingProxyType({}))

    def __post_init__(self) -> None:
        """Freeze the mappings (read-only views) and the arrays (not writeable)."""
        arrays = {}
        for name, array in self.extra_arrays.items():
            frozen = np.array(array, dtype=float)
            frozen.setflags(write=False)
            arrays[name] = frozen
        object.__setattr__(self, "extra", MappingProxyType(dict(self.extra)))
        object.__setattr__(self, "extra_arrays", MappingProxyType(arrays))

    @property
    def params(self) -> HopParams:
        """The parameters (with the robot's mass and sole)."""
        return self.design.params

    @property
    def plan(self) -> HopPlan:
        """The planner's result."""
        return self.design.plan

    @property
    def refs(self) -> JointReferences:
        """The joint references."""
        return self.design.refs

    @property
    def dynamics(self) -> DynamicsCheck:
        """The true-dynamics check."""
        return self.design.dynamics

    @property
    def warnings(self) -> tuple[str, ...]:
        """Every non-fatal finding of the planner, the joint limits and the dynamics."""
        return self.design.warnings

    @property
    def duration(self) -> float:
        """Length of the motion [s]."""
        return float(self.plan.duration)

    def index_at(self, t: float) -> int:
        """Sample index nearest to time ``t`` [s], clipped to the motion."""
        n = len(self.samples)
        return int(min(max(round(t * self.rate_hz), 0), n - 1))


def compute_view(params: HopParams, robot: Any, rate_hz: float, final: bool) -> DesignView:
    """Design ``params`` on ``robot`` at ``rate_hz`` [Hz] with :func:`core.pipeline.design_hop`.

    A preview (not ``final``) keeps every ZMP at the sole's centre (``place_zmp=False``): the places are tried
    in the final pass only, which decides the verdict; a preview that tried them took 0.6 s instead of 0.08 s.

    Raises:
        HopDesignerError: When the design is infeasible or its references cannot be computed.
    """
    design = design_hop(params, robot, rate_hz, place_zmp=final)
    samples = design.plan.sample(rate_hz)
    dyn = design.dynamics
    deflection = np.abs(np.asarray(dyn.deflection, dtype=float))
    energy = np.asarray(dyn.elastic_energy, dtype=float)
    n = len(samples)
    deflection_max = deflection.max(axis=1) if deflection.size else np.zeros(n)
    energy_total = energy.sum(axis=1) if energy.size else np.zeros(n)
    extra = {
        "touchdown_force": float(dyn.touchdown_force),
        "max_deflection": float(np.max(dyn.max_abs_deflection, initial=0.0)),
        "max_deflection_allowed": float(np.min(dyn.max_deflection_allowed, initial=np.inf)),
        "elastic_energy": float(np.max(energy_total, initial=0.0)),
    }
    arrays = {
        "q_sagittal": np.asarray(design.refs.q_sag, dtype=float),
        "deflection_max": deflection_max,
        "elastic_energy": energy_total,
    }
    return DesignView(design, samples, rate_hz, final, extra, arrays)


def export_files(params: HopParams, robot: Any, rate_hz: float, shown: DesignView | None) -> dict[str, bytes]:
    """The files ``hop-designer export`` writes for ``params`` (on ``robot``'s mass and sole) at ``rate_hz``.

    The ``shown`` view is reused when it is that very design, final, at that rate: no recomputation.

    Raises:
        HopDesignerError: When the design is infeasible, its references fail, or the exported motion
            fails its independent check (:class:`core.export_check.UnsafeMotion`).
    """
    if shown is not None and shown.final and shown.rate_hz == rate_hz and shown.params == params:
        design = shown.design
    else:
        design = compute_view(params, robot, rate_hz, final=True).design
    return render_design(design, robot)
