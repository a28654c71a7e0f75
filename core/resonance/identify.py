"""Identification of the resonance frequencies δ₁ (and δ₂) from a chirp experiment log.

The frequency response and its modal fit are in :mod:`core.resonance.modal_fit` (which avoids the
sweep-rate bias of reading the deflection envelope against the instantaneous frequency). This
module finds the candidate peaks common to the joints, fits each in every joint (per-joint
estimates, to report and to compare), then fits the joints that confirm it together with one
shared denominator (each joint weighted by its own noise level), and raises the flags: the joints
disagree, the peak at the band edge, the log too short or too noisy.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from core.resonance.chirp_log import ChirpLog
from core.resonance.modal_fit import (
    MIN_SIGNIFICANCE,
    OVERSAMPLE,
    FrequencyResponse,
    ModeEstimate,
    NoPeak,
    deflection_envelope,
    fit_window,
    frequency_response,
    mode_at,
)
from robot.errors import LogError

__all__ = [
    "FrequencyResponse",
    "IdentificationResult",
    "ModeEstimate",
    "deflection_envelope",
    "frequency_response",
    "identify_resonance",
]

#: Smallest ratio of the peak amplitude to the band's smallest amplitude that counts as a peak.
MIN_PEAK_CONTRAST = 1.5
#: Prominence (amplitude ratio, 1 dB) a peak of the smoothed response needs to be a candidate. Small:
#: a weakly excited mode can sit on the quasi-static background of the next mode (the soft-ankle
#: robot's first mode rises only 2-4 dB above it); the noise criterion and the modal fit reject ripple.
MIN_PROMINENCE = 1.12
#: Smallest amplitude of a candidate peak relative to the joint's largest amplitude (-20 dB).
MIN_RELATIVE_PEAK = 0.1
#: Rise over its base (in noise levels of |H|) a candidate peak needs.
NOISE_PROMINENCE = 4.0
#: Relative 1σ uncertainty above which a log is called too noisy to tell δ at 1 %.
NOISY_RELATIVE_UNCERTAINTY = 0.01


@dataclass(frozen=True)
class IdentificationResult:
    """δ₁ (and δ₂ when the sweep shows it) identified from a chirp log.

    Attributes:
        delta1: Combined first resonance over the joints.
        delta2: Combined second resonance, or None when the sweep does not show it.
        per_joint: (joint, first resonance, second resonance or None) for every joint.
        response: The frequency response the estimates come from.
        joints_disagree: A joint's own δ₁ lies more than 3σ and more than 1 % from the shared fit's.
            Only joints the mode clearly moves are compared (own-fit significance, resonant
            amplitude over residual, at least ``MIN_SIGNIFICANCE``): a joint the mode barely moves
            (the knees in mode 1) has an own fit biased by the other modes' background, which its
            uncertainty does not cover.
        peak_at_band_edge: The flanks of the δ₁ peak (δ₁ ± 3ζδ₁, three half-power half-widths)
            reach an edge of the swept band.
        too_short: The log ends less than 3 decay times after the sweep passed δ₁, or holds
            fewer than 5 periods of δ₁.
        too_noisy: The relative uncertainty of δ₁ exceeds 1 %.
        warnings: Human-readable sentences for each raised flag.
    """

    delta1: ModeEstimate
    delta2: ModeEstimate | None
    per_joint: tuple[tuple[str, ModeEstimate, ModeEstimate | None], ...]
    response: FrequencyResponse
    joints_disagree: bool
    peak_at_band_edge: bool
    too_short: bool
    too_noisy: bool
    warnings: tuple[str, ...]


def _noise_level(response: FrequencyResponse, oversample: int) -> NDArray[np.float64]:
    """Standard deviation of the noise of |H| per bin and joint, shape (F, J).

    The noise of H is white once multiplied by √S_xx; its level is the median magnitude of the
    second difference over independent bins (1/T apart), which a resolved response barely has.
    """
    whitened = response.response * np.sqrt(response.excitation_power)[:, None]
    independent = whitened[::oversample]
    if independent.shape[0] < 3:
        return np.zeros(response.response.shape)
    second = independent[:-2] - 2.0 * independent[1:-1] + independent[2:]
    level = np.median(np.abs(second), axis=0) / (np.sqrt(6.0) * np.sqrt(np.log(2.0)))
    return level[None, :] / np.sqrt(response.excitation_power)[:, None]


def _candidates(response: FrequencyResponse, oversample: int) -> tuple[NDArray[np.intp], str]:
    """Bins of the peaks common to the joints, ascending, and why there are none (or "")."""
    amplitude = response.amplitude
    smooth = ndimage.uniform_filter1d(amplitude, oversample, axis=0, mode="nearest")
    contrast = np.max(smooth, axis=0) / np.maximum(np.min(smooth, axis=0), 1e-300)
    if np.all(contrast < MIN_PEAK_CONTRAST):
        listing = ", ".join(f"{n} {c:.3g}" for n, c in zip(response.joint_names, contrast, strict=True))
        return np.zeros(0, dtype=np.intp), (
            f"flat response: the largest amplitude is only {listing} times the smallest "
            f"(a peak needs {MIN_PEAK_CONTRAST:g})"
        )
    # Every joint's own peaks (MIN_PROMINENCE prominent, within 20 dB of that joint's largest
    # amplitude, and standing NOISE_PROMINENCE noise levels above their base), merged.
    from scipy import signal  # about 0.6 s to import: only the identification needs it

    noise = _noise_level(response, oversample)
    found = []
    # The peak that comes closest to the criteria: (shortfall, joint, bin, prominence, rise in noise levels).
    closest: tuple[float, int, int, float, float] | None = None
    for j in range(smooth.shape[1]):
        peaks, properties = signal.find_peaks(np.log(np.maximum(smooth[:, j], 1e-300)), prominence=0.0)
        prominence = np.exp(properties["prominences"])
        rise = smooth[peaks, j] * -np.expm1(-properties["prominences"]) / np.maximum(noise[peaks, j], 1e-300)
        high = smooth[peaks, j] >= MIN_RELATIVE_PEAK * np.max(smooth[:, j])
        keep = high & (prominence >= MIN_PROMINENCE) & (rise >= NOISE_PROMINENCE)
        found.append(peaks[keep])
        shortfall = np.minimum(np.log(prominence) / np.log(MIN_PROMINENCE), rise / NOISE_PROMINENCE)
        for i in np.flatnonzero(high):
            if closest is None or shortfall[i] > closest[0]:
                closest = (float(shortfall[i]), j, int(peaks[i]), float(prominence[i]), float(rise[i]))
    peaks = np.unique(np.concatenate(found)).astype(np.intp)
    if peaks.size == 0:
        largest = np.argmax(smooth / np.max(smooth, axis=0), axis=0)
        edge = "lower" if np.median(largest) < smooth.shape[0] // 2 else "upper"
        needs = (
            f"a peak needs {20 * np.log10(MIN_PROMINENCE):.0f} dB and {NOISE_PROMINENCE:g} noise levels, "
            f"within {-20 * np.log10(MIN_RELATIVE_PEAK):.0f} dB of the joint's largest amplitude"
        )
        if closest is None:
            found_text = f"the response has no local peak ({needs})"
        else:
            _, j, k, prominence_k, rise_k = closest
            found_text = (
                f"the most prominent, at {response.frequency[k]:.4g} Hz in {response.joint_names[j]}, rises "
                f"{20 * np.log10(prominence_k):.2g} dB and {rise_k:.2g} noise levels above its base ({needs})"
            )
        return peaks, (
            f"no peak stands out of the response: {found_text}; the largest amplitude lies at the {edge} "
            "edge of the band (sweep wider if the resonance lies beyond)"
        )
    return peaks, ""


@dataclass(frozen=True)
class _Mode:
    """One resonance: the shared fit (uncertainty as fitted and Birge-scaled), per-joint fits, reasons."""

    shared: ModeEstimate
    fitted: ModeEstimate
    estimates: list[ModeEstimate | None]
    reasons: list[str]


def _significant(estimates: list[ModeEstimate | None]) -> list[ModeEstimate]:
    """The joints' own estimates whose mode stands out of their residual (``MIN_SIGNIFICANCE``)."""
    return [e for e in estimates if e is not None and e.significance >= MIN_SIGNIFICANCE]


def _fit_at(response: FrequencyResponse, peak: int, oversample: int) -> tuple[_Mode | None, list[str]]:
    """The resonance at bin ``peak``, or None with the joints' reasons."""
    estimates: list[ModeEstimate | None] = []
    reasons = []
    bins: list[int] = []
    windows: list[slice] = []
    f = response.frequency
    for j, joint in enumerate(response.joint_names):
        amplitude = response.amplitude[:, j]
        search = slice(max(peak - oversample, 0), peak + oversample + 1)
        k = search.start + int(np.argmax(amplitude[search]))
        bins.append(k)
        windows.append(fit_window(response, j, k, oversample))
        try:
            estimate = mode_at(response, [j], [k], windows[-1], oversample)
        except NoPeak as reason:
            estimates.append(None)
            reasons.append(f"{joint}: {reason}")
            continue
        if abs(estimate.frequency - f[peak]) > 0.25 * f[peak] or estimate.uncertainty > 0.05 * estimate.frequency:
            estimates.append(None)
            reasons.append(f"{joint}: no clear resonance near {f[peak]:.4g} Hz")
            continue
        estimates.append(estimate)
    confirmed = [j for j, e in enumerate(estimates) if e is not None]
    if not confirmed:
        return None, reasons
    # The fit window of the joint that shows the peak best; all confirming joints fitted together in it.
    best = min(confirmed, key=lambda j: _relative(estimates[j]))
    try:
        combined: ModeEstimate | None = mode_at(
            response, confirmed, [bins[j] for j in confirmed], windows[best], oversample, confirmed.index(best)
        )
    except NoPeak:
        combined = estimates[best]
    if combined is None or abs(combined.frequency - f[peak]) > 0.25 * f[peak]:
        combined = estimates[best]
    if combined is None:  # cannot happen: ``best`` is a confirmed joint; keeps the type exact without assert
        return None, reasons
    fitted = combined
    significant = _significant(estimates)
    if len(significant) > 1:
        # Uncertainty scaled by the Birge ratio when the joints that show the mode clearly scatter
        # more than their uncertainties (the others' own fits are biased, see joints_disagree).
        values = np.array([e.frequency for e in significant])
        sigmas = np.array([max(e.uncertainty, 1e-12) for e in significant])
        birge = float(np.sqrt(np.sum(((values - combined.frequency) / sigmas) ** 2) / (values.size - 1)))
        combined = dataclasses.replace(combined, uncertainty=combined.uncertainty * max(birge, 1.0))
    return _Mode(combined, fitted, estimates, reasons), reasons


def _relative(estimate: ModeEstimate | None) -> float:
    return float("inf") if estimate is None else estimate.uncertainty / estimate.frequency


def _time_past(log: ChirpLog, frequency: float) -> float:
    """The last time [s] the sweep's instantaneous frequency crosses (or touches) ``frequency``.

    Up-sweeps, down-sweeps and non-monotonic sweeps alike; the time of the closest frequency when
    the sweep never reaches it.
    """
    offset = log.frequency - frequency
    crossings = np.flatnonzero(offset[:-1] * offset[1:] <= 0.0)
    index = int(crossings[-1]) + 1 if crossings.size else int(np.argmin(np.abs(offset)))
    return float(log.time[index])


def _find_modes(response: FrequencyResponse, oversample: int) -> list[_Mode]:
    """δ₁ and (when confirmed) δ₂: the lowest confirmed candidate and the next one above 1.5 δ₁.

    Raises:
        LogError: No joint shows a resonance peak in the swept band.
    """
    f = response.frequency
    peaks, reason = _candidates(response, oversample)
    band = f"{response.band[0]:.4g}-{response.band[1]:.4g} Hz"
    if reason:
        raise LogError(f"no resonance peak in the swept band {band}: {reason}")
    modes: list[_Mode] = []
    failures: list[str] = []
    for peak in peaks:
        mode, reasons = _fit_at(response, int(peak), oversample)
        if mode is not None and not response.band[0] <= mode.shared.frequency <= response.band[1]:
            # Only modes inside the swept band are reported: a fit outside it is an extrapolation.
            failures.append(f"the fit near {f[peak]:.4g} Hz lands at {mode.shared.frequency:.4g} Hz, outside the sweep")
            continue
        if mode is not None:
            if not modes or f[peak] > 1.5 * modes[0].shared.frequency:
                modes.append(mode)
        else:
            failures.extend(reasons)
        if len(modes) == 2:
            break
    if not modes:
        raise LogError(f"no resonance peak in the swept band {band}: " + "; ".join(failures))
    return modes


def _disagreement(per_joint: tuple[tuple[str, ModeEstimate, ModeEstimate | None], ...], fitted: ModeEstimate) -> str:
    """The warning when a clearly moved joint's own δ₁ is > 3σ and > 1 % off the shared fit, else ""."""
    # Each joint that shows the mode clearly, against the shared fit (its uncertainty as fitted,
    # before the Birge scaling that a disagreement itself inflates).
    outliers = [
        (joint, e)
        for joint, e, _ in per_joint
        if e.significance >= MIN_SIGNIFICANCE
        and abs(e.frequency - fitted.frequency) > 3.0 * np.hypot(e.uncertainty, fitted.uncertainty)
        and abs(e.frequency - fitted.frequency) > 0.01 * fitted.frequency
    ]
    if not outliers:
        return ""
    listing = ", ".join(
        f"{n} {e.frequency:.4g} ± {e.uncertainty:.2g} Hz" for n, e, _ in per_joint if e.significance >= MIN_SIGNIFICANCE
    )
    return (
        f"the joints disagree on δ₁ by more than 3σ and 1 %: {listing}; "
        f"off the shared fit {fitted.frequency:.4g} ± {fitted.uncertainty:.2g} Hz: {', '.join(n for n, _ in outliers)}"
    )


def _quality_warnings(log: ChirpLog, response: FrequencyResponse, delta1: ModeEstimate) -> tuple[str, str, str]:
    """The band-edge, too-short and too-noisy warnings for δ₁ (each "" when not raised)."""
    f = response.frequency
    flank = 3.0 * delta1.damping_ratio * delta1.frequency
    at_edge = ""
    if delta1.frequency - flank <= f[0] or delta1.frequency + flank >= f[-1]:
        at_edge = (
            f"δ₁ = {delta1.frequency:.4g} Hz: its peak (δ₁ ± 3ζδ₁) reaches the edge of the swept band "
            f"{response.band[0]:.4g}-{response.band[1]:.4g} Hz; sweep wider"
        )
    passed = _time_past(log, delta1.frequency)
    decay = 1.0 / (2.0 * np.pi * delta1.frequency * max(delta1.damping_ratio, 1e-6))
    too_short = ""
    if log.time[-1] - passed < 3.0 * decay or log.duration * delta1.frequency < 5.0:
        too_short = (
            f"the log is too short: it ends {log.time[-1] - passed:.3g} s after the sweep passed δ₁ "
            f"(3 decay times are {3 * decay:.3g} s) and spans {log.duration * delta1.frequency:.3g} periods "
            "of δ₁ (5 needed)"
        )
    too_noisy = ""
    if delta1.uncertainty > NOISY_RELATIVE_UNCERTAINTY * delta1.frequency:
        too_noisy = (
            f"the log is too noisy to tell δ₁ within {100 * NOISY_RELATIVE_UNCERTAINTY:g} %: "
            f"δ₁ = {delta1.frequency:.4g} ± {delta1.uncertainty:.2g} Hz"
        )
    return at_edge, too_short, too_noisy


def identify_resonance(log: ChirpLog, oversample: int = OVERSAMPLE) -> IdentificationResult:
    """Identify δ₁ (and δ₂ if the sweep shows it) from a chirp log.

    Candidate peaks are every joint's 6 dB prominent peaks within 20 dB of that joint's largest
    amplitude; each candidate is fitted in every joint. δ₁ is the
    lowest candidate that a joint confirms, δ₂ the next one above 1.5 δ₁. A joint that does not show
    a resonance (e.g. one the first mode barely moves) is left out of it with a warning.

    Args:
        log: The validated chirp log.
        oversample: Zero-padding factor of the spectra.

    Returns:
        The combined and per-joint estimates with the flags of :class:`IdentificationResult`.

    Raises:
        LogError: No joint shows a resonance peak in the swept band (flat response, peak at the
            band edge, or too noisy); the message gives each joint's reason.
    """
    response = frequency_response(log, oversample)
    modes = _find_modes(response, oversample)
    delta1, firsts = modes[0].shared, modes[0].estimates
    seconds: list[ModeEstimate | None] = modes[1].estimates if len(modes) > 1 else [None] * len(firsts)
    delta2 = modes[1].shared if len(modes) > 1 else None
    per_joint = tuple(
        (joint, first, second)
        for joint, first, second in zip(log.joint_names, firsts, seconds, strict=True)
        if first is not None
    )
    disagree = _disagreement(per_joint, modes[0].fitted)
    at_edge, too_short, too_noisy = _quality_warnings(log, response, delta1)
    warnings = [f"left out of δ₁: {r}" for r in modes[0].reasons]
    warnings += [w for w in (disagree, at_edge, too_short, too_noisy) if w]
    return IdentificationResult(
        delta1=delta1,
        delta2=delta2,
        per_joint=per_joint,
        response=response,
        joints_disagree=bool(disagree),
        peak_at_band_edge=bool(at_edge),
        too_short=bool(too_short),
        too_noisy=bool(too_noisy),
        warnings=tuple(warnings),
    )
