"""Identification of the resonance frequencies δ₁ (and δ₂) from a chirp experiment log.

The estimator avoids the sweep-rate bias of reading the deflection envelope against the
instantaneous frequency (a fast up-sweep shows the peak late, i.e. at a too high frequency):

1. The excitation x(t) is the logged ``excitation`` column, or, when absent, a unit chirp
   sin(2π ∫ f dt) rebuilt from the ``frequency`` column (this assumes a constant excitation
   amplitude over the sweep).
2. The frequency response H(f) = S_xy / S_xx of every deflection is estimated with
   :func:`scipy.signal.csd` and :func:`scipy.signal.welch` over one boxcar segment spanning the
   whole (zero-padded) log. For a test that starts at rest this is the exact ratio of the two
   spectra, whatever the sweep rate.
3. Around the largest amplitude in the swept band, a second-order modal model
   H(s) = (b₀ + b₁s + b₂s²) / (s² + a₁s + a₀) is fitted to the complex H by Sanathanan–Koerner
   iterations (SNR-weighted least squares). δ = √a₀ / 2π is the natural frequency, with a 1σ
   uncertainty from the fit's covariance; the amplitude peak is located to a fraction of a bin
   by parabolic interpolation of log |H|.
4. Per-joint estimates are combined by inverse-variance weighting (uncertainty scaled by the
   Birge ratio when the joints scatter more than their uncertainties).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import fft, integrate, ndimage, signal

from core.chirp_log import ChirpLog
from core.errors import LogError

__all__ = [
    "FrequencyResponse",
    "IdentificationResult",
    "ModeEstimate",
    "deflection_envelope",
    "frequency_response",
    "identify_resonance",
]

#: Zero-padding factor of the spectra (bins per independent bin 1/T).
OVERSAMPLE = 8
#: Smallest ratio of the peak amplitude to the band's smallest amplitude that counts as a peak.
MIN_PEAK_CONTRAST = 1.5
#: Amplitude ratio bounding the fitted region around a peak.
HALF_POWER = 1.0 / np.sqrt(2.0)
#: Prominence (amplitude ratio) a peak of the smoothed response needs to be a candidate.
MIN_PROMINENCE = 2.0
#: Smallest amplitude of a candidate peak relative to the joint's largest amplitude (-20 dB).
MIN_RELATIVE_PEAK = 0.1
#: Relative 1σ uncertainty above which a log is called too noisy to tell δ at 1 %.
NOISY_RELATIVE_UNCERTAINTY = 0.01
#: Relative 1σ uncertainty above which the estimate is refused.
MAX_RELATIVE_UNCERTAINTY = 0.2


@dataclass(frozen=True)
class FrequencyResponse:
    """Deflection per unit excitation against frequency, inside the swept band.

    Attributes:
        frequency: Frequencies [Hz], shape (F,).
        response: Complex frequency response [rad per excitation unit], shape (F, J).
        excitation_power: Excitation power spectral density (any unit), shape (F,).
        joint_names: The J joints.
        band: Lowest and highest instantaneous frequency of the sweep [Hz].
        resolution: Independent frequency resolution 1/T [Hz].
        method: ``"excitation"`` or ``"frequency column"`` (which x the response is relative to).
    """

    frequency: NDArray[np.float64]
    response: NDArray[np.complex128]
    excitation_power: NDArray[np.float64]
    joint_names: tuple[str, ...]
    band: tuple[float, float]
    resolution: float
    method: str

    @property
    def amplitude(self) -> NDArray[np.float64]:
        """|H| [rad per excitation unit], shape (F, J)."""
        return np.abs(self.response)


@dataclass(frozen=True)
class ModeEstimate:
    """One resonance seen in one joint's (or all joints') response.

    Attributes:
        frequency: Natural frequency δ [Hz] of the fitted modal model.
        uncertainty: 1σ uncertainty of ``frequency`` [Hz].
        peak_frequency: Frequency of the largest amplitude, interpolated between bins [Hz].
        damping_ratio: Damping ratio of the fitted mode [-].
        peak_amplitude: |H| at the peak [rad per excitation unit].
    """

    frequency: float
    uncertainty: float
    peak_frequency: float
    damping_ratio: float
    peak_amplitude: float


@dataclass(frozen=True)
class IdentificationResult:
    """δ₁ (and δ₂ when the sweep shows it) identified from a chirp log.

    Attributes:
        delta1: Combined first resonance over the joints.
        delta2: Combined second resonance, or None when the sweep does not show it.
        per_joint: (joint, first resonance, second resonance or None) for every joint.
        response: The frequency response the estimates come from.
        joints_disagree: The joints' δ₁ differ by more than 3σ and more than 1 %.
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


def frequency_response(log: ChirpLog, oversample: int = OVERSAMPLE) -> FrequencyResponse:
    """Estimate the deflections' frequency response H = S_xy / S_xx inside the swept band.

    Args:
        log: The chirp log.
        oversample: Zero-padding factor (bins per 1/T).

    Returns:
        The response on the bins between the lowest and highest logged frequency.

    Raises:
        LogError: The swept band is empty or holds no excitation power.
    """
    fs = log.sample_rate
    if log.excitation is not None:
        x = log.excitation
        method = "excitation"
    else:
        phase = 2.0 * np.pi * integrate.cumulative_trapezoid(log.frequency, log.time, initial=0.0)
        x = np.sin(phase)
        method = "frequency column"
    n = log.time.size
    nfft = fft.next_fast_len(oversample * n)
    options = {"fs": fs, "window": "boxcar", "nperseg": n, "nfft": nfft, "detrend": "constant", "axis": 0}
    f, pxx = signal.welch(x, **options)
    _, pxy = signal.csd(x[:, None], log.deflections, **options)
    band = (float(np.min(log.frequency)), float(np.max(log.frequency)))
    if not band[1] > band[0]:
        raise LogError(f"the frequency column is constant at {band[0]:.6g} Hz: no sweep to identify from")
    inside = (f >= band[0]) & (f <= band[1]) & (f > 0.0)
    if np.count_nonzero(inside) < 8 or not np.any(pxx[inside] > 0.0):
        raise LogError(
            f"the swept band {band[0]:.6g}-{band[1]:.6g} Hz holds {np.count_nonzero(inside)} frequency "
            "bins with excitation power; at least 8 are needed"
        )
    keep = inside & (pxx > 1e-6 * np.max(pxx[inside]))
    response = pxy[keep] / pxx[keep][:, None]
    return FrequencyResponse(
        frequency=f[keep],
        response=response,
        excitation_power=pxx[keep],
        joint_names=log.joint_names,
        band=band,
        resolution=fs / n,
        method=method,
    )


def deflection_envelope(log: ChirpLog) -> NDArray[np.float64]:
    """Deflection envelope |hilbert(y - mean y)| [rad], shape (N, J), to read against ``log.frequency``.

    This is the naive reading of a chirp test; its peak is biased by the sweep rate (late on an
    up-sweep). It is shown for comparison only; :func:`identify_resonance` does not use it.
    """
    centred = log.deflections - np.mean(log.deflections, axis=0)
    return np.abs(signal.hilbert(centred, axis=0))


def _fit_mode(
    w: NDArray[np.float64], h: NDArray[np.complex128], weight: NDArray[np.float64], oversample: int
) -> tuple[float, float, float]:
    """Fit (b₀ + b₁s + b₂s²)/(s² + a₁s + a₀) on s = iw; return (ωₙ [rad/s], σ(ωₙ), ζ)."""
    s = 1j * w
    denominator = np.ones_like(s)
    a0 = a1 = 0.0
    design = np.zeros((2 * w.size, 8))
    target = np.zeros(2 * w.size)
    for _ in range(12):
        scale = weight / np.abs(denominator)
        columns = np.column_stack([h, h * s, -np.ones_like(s), -1j * np.ones_like(s), -s, -1j * s, -(s**2), -1j * s**2])
        rhs = -(s**2) * h
        columns = columns * scale[:, None]
        rhs = rhs * scale
        design = np.vstack([columns.real, columns.imag])
        target = np.concatenate([rhs.real, rhs.imag])
        params = np.linalg.lstsq(design, target, rcond=None)[0]
        a0, a1 = float(params[0]), float(params[1])
        previous = denominator
        denominator = s**2 + a1 * s + a0
        if np.max(np.abs(denominator - previous) / np.abs(denominator)) < 1e-9:
            break
    if not (a0 > 0.0 and np.isfinite(a0) and np.isfinite(a1)):
        return float("nan"), float("inf"), float("nan")
    residual = target - design @ params
    dof = max(design.shape[0] - design.shape[1], 1)
    variance = float(residual @ residual) / dof * oversample
    try:
        covariance = variance * np.linalg.inv(design.T @ design)
    except np.linalg.LinAlgError:
        return float("nan"), float("inf"), float("nan")
    wn = float(np.sqrt(a0))
    sigma = float(np.sqrt(max(covariance[0, 0], 0.0))) / (2.0 * wn)
    return wn, sigma, a1 / (2.0 * wn)


class _NoPeak(Exception):
    """A candidate peak of one joint that the modal fit does not confirm (the reason is the message)."""


def _estimate(response: FrequencyResponse, j: int, k: int, oversample: int) -> ModeEstimate:
    """Fit the mode whose amplitude peak is at bin ``k`` of joint ``j``; raise _NoPeak when it fails."""
    f = response.frequency
    h = response.response[:, j]
    amplitude = np.abs(h)
    if 0 < k < f.size - 1:
        la, lb, lc = np.log(amplitude[k - 1 : k + 2])
        curvature = la - 2.0 * lb + lc
        offset = float(np.clip(0.5 * (la - lc) / curvature, -1.0, 1.0)) if curvature < 0.0 else 0.0
        peak_frequency = float(f[k] + offset * (f[1] - f[0]))
    else:
        peak_frequency = float(f[k])
    # Fit over the contiguous half-power region (within f/1.5..1.5 f), at least ±3 independent bins.
    lo = k
    while lo > 0 and amplitude[lo - 1] >= HALF_POWER * amplitude[k] and f[lo - 1] > f[k] / 1.5:
        lo -= 1
    hi = k
    while hi < f.size - 1 and amplitude[hi + 1] >= HALF_POWER * amplitude[k] and f[hi + 1] < 1.5 * f[k]:
        hi += 1
    lo, hi = max(min(lo, k - 3 * oversample), 0), min(max(hi, k + 3 * oversample), f.size - 1)
    weight = np.sqrt(response.excitation_power[lo : hi + 1])
    wn, sigma, zeta = _fit_mode(2.0 * np.pi * f[lo : hi + 1], h[lo : hi + 1], weight, oversample)
    delta, uncertainty = wn / (2.0 * np.pi), sigma / (2.0 * np.pi)
    if not (np.isfinite(delta) and 0.0 < zeta < 1.0 and response.band[0] <= delta <= response.band[1]):
        raise _NoPeak(
            f"the modal fit of the peak at {peak_frequency:.4g} Hz gives δ = {delta:.4g} Hz, damping ratio "
            f"{zeta:.3g} (a resonance needs 0 < ζ < 1 and δ inside the band)"
        )
    if not uncertainty <= MAX_RELATIVE_UNCERTAINTY * delta:
        raise _NoPeak(
            f"too noisy: the peak at {peak_frequency:.4g} Hz gives δ = {delta:.4g} ± {uncertainty:.3g} Hz, "
            f"more than {100 * MAX_RELATIVE_UNCERTAINTY:g} %"
        )
    return ModeEstimate(delta, uncertainty, peak_frequency, zeta, float(amplitude[k]))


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
    # Every joint's own peaks (6 dB prominent, within 20 dB of that joint's largest amplitude), merged.
    found = []
    for j in range(smooth.shape[1]):
        peaks, _ = signal.find_peaks(np.log(np.maximum(smooth[:, j], 1e-300)), prominence=np.log(MIN_PROMINENCE))
        found.append(peaks[smooth[peaks, j] >= MIN_RELATIVE_PEAK * np.max(smooth[:, j])])
    peaks = np.unique(np.concatenate(found)).astype(np.intp)
    if peaks.size == 0:
        largest = np.argmax(smooth / np.max(smooth, axis=0), axis=0)
        edge = "lower" if np.median(largest) < smooth.shape[0] // 2 else "upper"
        return peaks, (
            f"no peak stands {20 * np.log10(MIN_PROMINENCE):.0f} dB out of the response; the largest amplitude "
            f"lies at the {edge} edge of the band (sweep wider if the resonance lies beyond)"
        )
    return peaks, ""


def _fit_at(response: FrequencyResponse, peak: int, oversample: int) -> tuple[list[ModeEstimate | None], list[str]]:
    """Per-joint estimates of the resonance at bin ``peak`` (None where it does not show)."""
    estimates: list[ModeEstimate | None] = []
    reasons = []
    f = response.frequency
    for j, joint in enumerate(response.joint_names):
        amplitude = response.amplitude[:, j]
        window = slice(max(peak - oversample, 0), peak + oversample + 1)
        k = window.start + int(np.argmax(amplitude[window]))
        try:
            estimate = _estimate(response, j, k, oversample)
        except _NoPeak as reason:
            estimates.append(None)
            reasons.append(f"{joint}: {reason}")
            continue
        if abs(estimate.frequency - f[peak]) > 0.25 * f[peak] or estimate.uncertainty > 0.05 * estimate.frequency:
            estimates.append(None)
            reasons.append(f"{joint}: no clear resonance near {f[peak]:.4g} Hz")
            continue
        estimates.append(estimate)
    return estimates, reasons


def _combine(estimates: list[ModeEstimate]) -> ModeEstimate:
    values = np.array([e.frequency for e in estimates])
    sigmas = np.array([max(e.uncertainty, 1e-12) for e in estimates])
    weights = sigmas**-2
    mean = float(np.sum(weights * values) / np.sum(weights))
    sigma = float(np.sqrt(1.0 / np.sum(weights)))
    if values.size > 1:
        birge = float(np.sqrt(np.sum(weights * (values - mean) ** 2) / (values.size - 1)))
        sigma *= max(birge, 1.0)

    def average(name: str) -> float:
        return float(np.sum(weights * np.array([getattr(e, name) for e in estimates])) / np.sum(weights))

    return ModeEstimate(mean, sigma, average("peak_frequency"), average("damping_ratio"), average("peak_amplitude"))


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
    f = response.frequency
    peaks, reason = _candidates(response, oversample)
    band = f"{response.band[0]:.4g}-{response.band[1]:.4g} Hz"
    if reason:
        raise LogError(f"no resonance peak in the swept band {band}: {reason}")
    modes: list[tuple[list[ModeEstimate | None], list[str]]] = []
    failures: list[str] = []
    for peak in peaks:
        estimates, reasons = _fit_at(response, int(peak), oversample)
        if any(e is not None for e in estimates):
            if not modes or f[peak] > 1.5 * _combine([e for e in modes[0][0] if e is not None]).frequency:
                modes.append((estimates, reasons))
        else:
            failures.extend(reasons)
        if len(modes) == 2:
            break
    if not modes:
        raise LogError(f"no resonance peak in the swept band {band}: " + "; ".join(failures))
    firsts, first_reasons = modes[0]
    delta1 = _combine([e for e in firsts if e is not None])
    seconds: list[ModeEstimate | None] = modes[1][0] if len(modes) > 1 else [None] * len(firsts)
    delta2 = _combine([e for e in seconds if e is not None]) if len(modes) > 1 else None
    warnings = [f"left out of δ₁: {r}" for r in first_reasons]
    per_joint = tuple(
        (joint, first, second)
        for joint, first, second in zip(log.joint_names, firsts, seconds, strict=True)
        if first is not None
    )
    values = np.array([e.frequency for _, e, _ in per_joint])
    sigmas = np.array([e.uncertainty for _, e, _ in per_joint])
    spread = np.abs(values[:, None] - values[None, :])
    joint_sigma = np.sqrt(sigmas[:, None] ** 2 + sigmas[None, :] ** 2)
    disagree = bool(np.any((spread > 3.0 * joint_sigma) & (spread > 0.01 * delta1.frequency)))
    if disagree:
        listing = ", ".join(f"{n} {e.frequency:.4g} ± {e.uncertainty:.2g} Hz" for n, e, _ in per_joint)
        warnings.append(f"the joints disagree on δ₁ by more than 3σ and 1 %: {listing}")
    flank = 3.0 * delta1.damping_ratio * delta1.frequency
    at_edge = bool(delta1.frequency - flank <= f[0] or delta1.frequency + flank >= f[-1])
    if at_edge:
        warnings.append(
            f"δ₁ = {delta1.frequency:.4g} Hz: its peak (δ₁ ± 3ζδ₁) reaches the edge of the swept band "
            f"{response.band[0]:.4g}-{response.band[1]:.4g} Hz; sweep wider"
        )
    passed = log.time[
        np.searchsorted(np.maximum.accumulate(log.frequency), delta1.frequency).clip(0, log.time.size - 1)
    ]
    decay = 1.0 / (2.0 * np.pi * delta1.frequency * max(delta1.damping_ratio, 1e-6))
    too_short = bool(log.time[-1] - passed < 3.0 * decay or log.duration * delta1.frequency < 5.0)
    if too_short:
        warnings.append(
            f"the log is too short: it ends {log.time[-1] - passed:.3g} s after the sweep passed δ₁ "
            f"(3 decay times are {3 * decay:.3g} s) and spans {log.duration * delta1.frequency:.3g} periods "
            "of δ₁ (5 needed)"
        )
    too_noisy = bool(delta1.uncertainty > NOISY_RELATIVE_UNCERTAINTY * delta1.frequency)
    if too_noisy:
        warnings.append(
            f"the log is too noisy to tell δ₁ within {100 * NOISY_RELATIVE_UNCERTAINTY:g} %: "
            f"δ₁ = {delta1.frequency:.4g} ± {delta1.uncertainty:.2g} Hz"
        )
    return IdentificationResult(
        delta1=delta1,
        delta2=delta2,
        per_joint=per_joint,
        response=response,
        joints_disagree=disagree,
        peak_at_band_edge=at_edge,
        too_short=too_short,
        too_noisy=too_noisy,
        warnings=tuple(warnings),
    )
