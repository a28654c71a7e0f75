"""The robot's resonance (§III-A).

The modal model of the clamped robot (δ₁, δ₂), its constrained dynamics, chirp logs, simulated chirp
experiments and the identification of δ₁ from a log.
"""

from core.resonance.chirp_log import ChirpLog, read_chirp_log, write_chirp_log
from core.resonance.chirp_sim import ChirpExperiment, simulate_chirp, simulate_chirp_linear
from core.resonance.clamped import ClampedDynamics
from core.resonance.identify import IdentificationResult, ModeEstimate, identify_resonance
from core.resonance.model import (
    PAPER_COM_X,
    PAPER_Z0,
    ReducedModel,
    ResonanceMode,
    ResonanceResult,
    reduced_model,
    resonance_frequencies,
)

__all__ = [
    "PAPER_COM_X",
    "PAPER_Z0",
    "ChirpExperiment",
    "ChirpLog",
    "ClampedDynamics",
    "IdentificationResult",
    "ModeEstimate",
    "ReducedModel",
    "ResonanceMode",
    "ResonanceResult",
    "identify_resonance",
    "read_chirp_log",
    "reduced_model",
    "resonance_frequencies",
    "simulate_chirp",
    "simulate_chirp_linear",
    "write_chirp_log",
]
