"""The 1σ uncertainty of the identified δ₁ is honest: the scatter of the estimate over noise realisations is
what the fit reports, neither more (a σ inflated ×2 would pass any "error < kσ" check) nor less.
"""

from __future__ import annotations

import numpy as np
import pytest

import robot
from core.resonance.chirp_log import ChirpLog
from core.resonance.chirp_sim import ChirpExperiment, simulate_chirp_linear
from core.resonance.identify import identify_resonance
from core.resonance.modal_fit import fit_modal
from core.resonance.model import resonance_frequencies, solve_modes

REALISATIONS = 300


@pytest.mark.parametrize("joints", [1, 2])
@pytest.mark.parametrize("noise", [0.02, 0.1])
def test_the_fit_s_sigma_is_the_scatter_of_its_estimate(joints: int, noise: float) -> None:
    # A known resonance (1.1 Hz, ζ = 0.05) seen through `joints` responses with complex white noise of the
    # given level per bin; 300 realisations give the scatter of ωₙ to about ±4 %.
    wn, zeta = 2.0 * np.pi * 1.1, 0.05
    w = np.linspace(0.6 * wn, 1.4 * wn, 80)
    s = 1j * w
    h0 = np.column_stack([g * wn**2 / (s**2 + 2.0 * zeta * wn * s + wn**2) for g in (1.0, -0.4)[:joints]])
    rng = np.random.default_rng(7)
    estimates, sigmas = np.empty(REALISATIONS), np.empty(REALISATIONS)
    for k in range(REALISATIONS):
        h = h0 + noise * (rng.standard_normal(h0.shape) + 1j * rng.standard_normal(h0.shape)) / np.sqrt(2.0)
        fit = fit_modal(w, h, np.ones_like(w), 1)
        estimates[k], sigmas[k] = fit.wn, fit.sigma
    scatter = float(np.std(estimates, ddof=1))
    assert abs(np.mean(estimates) - wn) < 3.0 * scatter / np.sqrt(REALISATIONS) + 1e-3 * scatter  # unbiased
    assert 0.85 < scatter / float(np.mean(sigmas)) < 1.15  # ×2 would give 0.5, ×0.5 would give 2
    assert np.std(sigmas) < 0.2 * np.mean(sigmas)  # each realisation's σ, not only their mean


@pytest.mark.slow
def test_the_identified_sigma_covers_the_error_of_noisy_logs() -> None:
    """Over 40 noise realisations of one 10 s chirp (3 mrad sensor noise): the reported σ covers the rms error.

    The identified σ is the shared fit's, scaled up by the Birge ratio when the joints scatter more than their
    own fits say: conservative by design (rms error / σ measured 0.69 here, 0.6-1.1 over noise levels), so this
    bounds it both ways loosely; the fit's own σ is held to ±15 % above.
    """
    model = resonance_frequencies(robot.load("compliant_biped")).model
    delta1 = solve_modes(model)[0].frequency
    log = simulate_chirp_linear(model, ChirpExperiment(duration=10.0, noise=0.0))
    rng = np.random.default_rng(11)
    errors, sigmas = [], []
    for _ in range(40):
        noisy = log.deflections + 3e-3 * rng.standard_normal(log.deflections.shape)
        result = identify_resonance(ChirpLog(log.time, log.frequency, noisy, log.joint_names, log.excitation))
        errors.append(result.delta1.frequency - delta1)
        sigmas.append(result.delta1.uncertainty)
    ratio = float(np.sqrt(np.mean(np.square(errors))) / np.mean(sigmas))
    assert 0.45 < ratio < 1.5, ratio  # σ neither too small (the dangerous side) nor several times too large
