"""Identification of δ₁ from chirp logs: bias-free across stiffness, damping, noise and sweep rate; flags; errors."""

from __future__ import annotations

import dataclasses
import itertools
import re

import numpy as np
import pytest

import robot
from core.resonance.chirp_log import ChirpLog
from core.resonance.chirp_sim import ChirpExperiment, simulate_chirp, simulate_chirp_linear
from core.resonance.identify import deflection_envelope, identify_resonance
from core.resonance.modal_fit import MIN_SIGNIFICANCE
from core.resonance.model import ReducedModel, reduced_model, resonance_frequencies, solve_modes
from robot.errors import LogError


@pytest.fixture(scope="module")
def biped() -> robot.Robot:
    return robot.load("compliant_biped")


@pytest.fixture(scope="module")
def model(biped: robot.Robot) -> ReducedModel:
    return resonance_frequencies(biped).model


def _scaled(model: ReducedModel, ankle: float, knee: float) -> ReducedModel:
    scale = np.array([ankle, knee])
    return dataclasses.replace(
        model,
        stiffness=model.stiffness * scale,
        stiffnesses=tuple(tuple(k * s for k in ks) for ks, s in zip(model.stiffnesses, scale, strict=True)),
    )


SWEEPS = {"fast log 10 s": ("logarithmic", 10.0), "log 30 s": ("logarithmic", 30.0), "linear 60 s": ("linear", 60.0)}
STIFFNESS = {"soft": (0.8, 1.0), "paper": (1.0, 1.0), "stiff": (1.4, 0.8)}


@pytest.mark.parametrize("noise", [0.0, 2e-4])
@pytest.mark.parametrize("damping", [0.02, 0.05, 0.1])
@pytest.mark.parametrize("stiffness", list(STIFFNESS))
def test_identification_recovers_the_model_delta1_within_1_percent(
    model: ReducedModel, stiffness: str, damping: float, noise: float
) -> None:
    scaled = _scaled(model, *STIFFNESS[stiffness])
    delta1 = solve_modes(scaled)[0].frequency
    for sweep, duration in SWEEPS.values():
        experiment = ChirpExperiment(duration=duration, sweep=sweep, damping=damping, noise=noise, seed=3)  # type: ignore[arg-type]
        result = identify_resonance(simulate_chirp_linear(scaled, experiment))
        error = result.delta1.frequency / delta1 - 1.0
        assert abs(error) < 0.01, (sweep, duration, result.delta1)
        assert abs(result.delta1.frequency - delta1) < 5 * result.delta1.uncertainty + 1e-4  # σ: test_identify_u…
        assert 0.0 < result.delta1.damping_ratio < 0.3


def test_without_the_excitation_column_the_frequency_column_suffices(model: ReducedModel) -> None:
    log = simulate_chirp_linear(model, ChirpExperiment(duration=12.0))
    bare = ChirpLog(log.time, log.frequency, log.deflections, log.joint_names)
    result = identify_resonance(bare)
    assert result.response.method == "frequency column"
    assert result.delta1.frequency == pytest.approx(solve_modes(model)[0].frequency, rel=0.01)


def test_a_fast_sweep_biases_the_envelope_but_not_the_estimate(model: ReducedModel) -> None:
    delta1 = solve_modes(model)[0].frequency
    log = simulate_chirp_linear(model, ChirpExperiment(duration=10.0, noise=0.0))
    envelope_peak = log.frequency[np.argmax(deflection_envelope(log)[:, 0])]
    assert envelope_peak > 1.1 * delta1  # the naive reading is late on an up-sweep
    assert identify_resonance(log).delta1.frequency == pytest.approx(delta1, rel=0.005)


def test_full_pinocchio_simulation_agrees_with_the_linear_one(biped: robot.Robot, model: ReducedModel) -> None:
    experiment = ChirpExperiment(duration=8.0, noise=0.0, excitation_noise=0.0)
    full = simulate_chirp(biped, model.q_sag, experiment)
    linear = simulate_chirp_linear(model, experiment)
    assert full.joint_names == linear.joint_names == ("l_ankle_pitch", "r_ankle_pitch", "l_knee_pitch", "r_knee_pitch")
    dynamic = np.ptp(linear.deflections, axis=0)
    assert np.all(np.max(np.abs(full.deflections - linear.deflections), axis=0) < 0.03 * dynamic)
    assert identify_resonance(full).delta1.frequency == pytest.approx(solve_modes(model)[0].frequency, rel=0.01)


def test_delta2_when_the_sweep_reaches_it(model: ReducedModel) -> None:
    result = identify_resonance(simulate_chirp_linear(model, ChirpExperiment(f_stop=15.0, duration=30.0)))
    assert result.delta2 is not None
    assert result.delta2.frequency == pytest.approx(solve_modes(model)[1].frequency, rel=0.01)
    short = identify_resonance(simulate_chirp_linear(model, ChirpExperiment()))
    assert short.delta2 is None


def test_flags_too_short_band_edge_and_too_noisy(model: ReducedModel) -> None:
    short = identify_resonance(simulate_chirp_linear(model, ChirpExperiment(duration=8.0, damping=0.03)))
    assert short.too_short and not short.peak_at_band_edge
    assert any(w.startswith("the log is too short") for w in short.warnings)
    edge = identify_resonance(simulate_chirp_linear(model, ChirpExperiment(f_start=1.0, duration=20.0)))
    assert edge.peak_at_band_edge
    assert edge.delta1.frequency == pytest.approx(1.1205, rel=0.01)
    assert any("reaches the edge of the swept band 1-8 Hz" in w for w in edge.warnings)
    noisy = identify_resonance(simulate_chirp_linear(model, ChirpExperiment(noise=3e-3, seed=1)))
    assert noisy.too_noisy
    clean = identify_resonance(simulate_chirp_linear(model, ChirpExperiment()))
    assert not (clean.too_short or clean.peak_at_band_edge or clean.too_noisy or clean.joints_disagree)


def test_joints_from_robots_with_different_ankles_are_flagged(model: ReducedModel) -> None:
    # Left leg from the paper's robot, right leg from one with a 10 % stiffer ankle (δ₁ 4 % higher).
    experiment = ChirpExperiment(duration=20.0)
    a = simulate_chirp_linear(model, experiment)
    b = simulate_chirp_linear(_scaled(model, 1.1, 1.0), experiment)
    columns = [a.deflections[:, 0], b.deflections[:, 1], a.deflections[:, 2], b.deflections[:, 3]]
    result = identify_resonance(ChirpLog(a.time, a.frequency, np.column_stack(columns), a.joint_names, a.excitation))
    assert result.joints_disagree
    (warning,) = [w for w in result.warnings if w.startswith("the joints disagree")]
    assert "l_ankle_pitch 1.12" in warning and "r_ankle_pitch 1." in warning
    own = {joint: e.frequency for joint, e, _ in result.per_joint}
    assert own["l_ankle_pitch"] == pytest.approx(solve_modes(model)[0].frequency, rel=0.01)
    assert own["r_ankle_pitch"] == pytest.approx(solve_modes(_scaled(model, 1.1, 1.0))[0].frequency, rel=0.01)


@pytest.mark.parametrize(("stiffness", "seed"), [("soft", 0), ("soft", 3), ("paper", 2)])
def test_joints_the_mode_barely_moves_do_not_raise_the_disagreement(
    model: ReducedModel, stiffness: str, seed: int
) -> None:
    # ζ = 0.1 with noise: the knees' own fits of mode 1 are biased by mode 2's background (these
    # seeds flagged a disagreement when every joint's own fit was compared); they are not significant.
    scaled = _scaled(model, *STIFFNESS[stiffness])
    result = identify_resonance(
        simulate_chirp_linear(scaled, ChirpExperiment(duration=30.0, damping=0.1, noise=2e-4, seed=seed))
    )
    assert not result.joints_disagree, result.warnings
    significance = {joint: e.significance for joint, e, _ in result.per_joint}
    assert min(significance["l_ankle_pitch"], significance["r_ankle_pitch"]) >= MIN_SIGNIFICANCE
    assert max(significance.get("l_knee_pitch", 0.0), significance.get("r_knee_pitch", 0.0)) < MIN_SIGNIFICANCE
    assert result.delta1.frequency == pytest.approx(solve_modes(scaled)[0].frequency, rel=0.01)


def test_a_down_sweep_log(model: ReducedModel) -> None:
    delta1 = solve_modes(model)[0].frequency
    down = identify_resonance(simulate_chirp_linear(model, ChirpExperiment(f_start=8.0, f_stop=0.25)))
    assert down.delta1.frequency == pytest.approx(delta1, rel=0.01)
    assert not (down.too_short or down.peak_at_band_edge or down.too_noisy or down.joints_disagree), down.warnings
    # Sweeping 8 → 0.6 Hz passes δ₁ 7 s before the end (less than 3 decay times): too short, whereas
    # the same sweep upwards passes it 23 s before the end.
    late = identify_resonance(simulate_chirp_linear(model, ChirpExperiment(f_start=8.0, f_stop=0.6)))
    assert late.too_short
    assert any(w.startswith("the log is too short: it ends 7 s after the sweep passed δ₁") for w in late.warnings)
    early = identify_resonance(simulate_chirp_linear(model, ChirpExperiment(f_start=0.6, f_stop=8.0)))
    assert not early.too_short


def test_joints_that_disagree_are_flagged(model: ReducedModel) -> None:
    experiment = ChirpExperiment(duration=20.0)
    a = simulate_chirp_linear(model, experiment)
    b = simulate_chirp_linear(_scaled(model, 1.1, 1.0), experiment)
    mixed = ChirpLog(
        a.time,
        a.frequency,
        np.column_stack([a.deflections[:, 0], b.deflections[:, 1]]),
        ("left", "right"),
        a.excitation,
    )
    result = identify_resonance(mixed)
    assert result.joints_disagree
    assert any(w.startswith("the joints disagree on δ₁ by more than 3σ and 1 %: left 1.12") for w in result.warnings)


def test_a_weakly_excited_first_mode_is_identified(model: ReducedModel) -> None:
    # Soft ankle, stiff knee: vertical shaking barely excites mode 1, whose peak rises only ≈ 2-4 dB
    # over mode 2's quasi-static background (it used to fail a 6 dB prominence rule).
    soft = _scaled(model, 0.7, 1.2)
    for damping in (0.05, 0.1):
        log = simulate_chirp_linear(soft, ChirpExperiment(damping=damping, noise=2e-4, seed=3))
        result = identify_resonance(log)
        assert result.delta1.frequency == pytest.approx(solve_modes(soft)[0].frequency, rel=0.01)
        assert not (result.joints_disagree or result.too_noisy), result.warnings


def test_flat_response_raises(model: ReducedModel) -> None:
    log = simulate_chirp_linear(model, ChirpExperiment(duration=10.0))
    rng = np.random.default_rng(0)
    assert log.excitation is not None
    flat = ChirpLog(
        log.time,
        log.frequency,
        1e-3 * log.excitation[:, None] + 1e-6 * rng.standard_normal((log.time.size, 1)),
        ("ankle",),
        log.excitation,
    )
    with pytest.raises(LogError) as error:
        identify_resonance(flat)
    assert str(error.value) == (
        "no resonance peak in the swept band 0.25-8 Hz: flat response: the largest amplitude is only ankle 1 "
        "times the smallest (a peak needs 1.5)"
    )


def test_resonance_outside_the_band_raises(model: ReducedModel) -> None:
    log = simulate_chirp_linear(model, ChirpExperiment(f_start=2.0, duration=10.0))
    with pytest.raises(LogError) as error:
        identify_resonance(
            ChirpLog(log.time, log.frequency, log.deflections[:, :2], log.joint_names[:2], log.excitation)
        )
    assert re.fullmatch(
        r"no resonance peak in the swept band 2-8 Hz: no peak stands out of the response: the most prominent, "
        r"at [0-9.]+ Hz in l_ankle_pitch, rises [0-9.]+ dB and [0-9.]+ noise levels above its base \(a peak needs "
        r"1 dB and 4 noise levels, within 20 dB of the joint's largest amplitude\); the largest amplitude lies "
        r"at the upper edge of the band \(sweep wider if the resonance lies beyond\)",
        str(error.value),
    )


def test_constant_frequency_column_raises() -> None:
    t = np.arange(200) / 100.0
    with pytest.raises(LogError, match="the frequency column is constant at 1 Hz: no sweep to identify from"):
        identify_resonance(ChirpLog(t, np.ones(200), np.sin(2 * np.pi * t), ("ankle",)))


def test_reduced_model_posture_roundtrip(biped: robot.Robot, model: ReducedModel) -> None:
    again = reduced_model(biped, model.q_sag)
    np.testing.assert_allclose(again.mass, model.mass)
    assert list(itertools.chain(*again.joints)) == ["l_ankle_pitch", "r_ankle_pitch", "l_knee_pitch", "r_knee_pitch"]


@pytest.mark.parametrize("field", ["duration", "sample_rate"])
@pytest.mark.parametrize("value", [float("nan"), float("inf"), 0.0, -1.0])
def test_experiment_refuses_non_finite_or_non_positive_duration_and_rate(field: str, value: float) -> None:
    from robot.errors import InvalidParameter

    with pytest.raises(InvalidParameter, match=f"{field} must be finite and > 0, got {value!r}"):
        ChirpExperiment(**{field: value})  # type: ignore[arg-type]


def test_a_peak_beside_a_zero_bin_is_read_at_its_bin_without_a_log_of_zero() -> None:
    """The slow fuzz's chirp logs once gave a peak beside an empty bin: log(0) warned, and the parabola was NaN."""
    import warnings

    from core.resonance.modal_fit import FrequencyResponse, _peak_frequency

    f = np.array([1.0, 1.1, 1.2, 1.3])
    response = np.array([[0.0], [2.0], [1.0], [0.5]], dtype=np.complex128)
    data = FrequencyResponse(f, response, np.ones(4), ("j",), (1.0, 1.3), 0.1, "excitation")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning fails the test
        assert _peak_frequency(data, 0, 1) == 1.1
        around = np.array([[1.0], [2.0], [1.0], [0.5]], dtype=np.complex128)  # a true peak: interpolated, symmetric
        assert _peak_frequency(dataclasses.replace(data, response=around), 0, 1) == pytest.approx(1.1, abs=1e-12)
