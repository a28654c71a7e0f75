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
from scipy import fft, integrate, signal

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
        peak_at_band_edge: The half-power band of δ₁ reaches an edge of the swept band.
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


def _estimate(response: FrequencyResponse, j: int, centre: int, joint: str, what: str, oversample: int) -> ModeEstimate:
    f = response.frequency
    h = response.response[:, j]
    amplitude = np.abs(h)
    k = centre
    if 0 < k < f.size - 1:
        la, lb, lc = np.log(amplitude[k - 1 : k + 2])
        curvature = la - 2.0 * lb + lc
        offset = 0.5 * (la - lc) / curvature if curvature < 0.0 else 0.0
        peak_frequency = float(f[k] + offset * (f[1] - f[0]))
    else:
        peak_frequency = float(f[k])
    # Fit over the contiguous region above half the peak amplitude, at least ±3 independent bins.
    lo = k
    while lo > 0 and amplitude[lo - 1] >= 0.5 * amplitude[k]:
        lo -= 1
    hi = k
    while hi < f.size - 1 and amplitude[hi + 1] >= 0.5 * amplitude[k]:
        hi += 1
    lo, hi = max(min(lo, k - 3 * oversample), 0), min(max(hi, k + 3 * oversample), f.size - 1)
    weight = np.sqrt(response.excitation_power[lo : hi + 1])
    wn, sigma, zeta = _fit_mode(2.0 * np.pi * f[lo : hi + 1], h[lo : hi + 1], weight, oversample)
    delta, uncertainty = wn / (2.0 * np.pi), sigma / (2.0 * np.pi)
    if not (np.isfinite(delta) and 0.0 < zeta < 1.0 and response.band[0] <= delta <= response.band[1]):
        raise LogError(
            f"no resonance peak in the response of joint '{joint}' ({what}): the modal fit around "
            f"{peak_frequency:.4g} Hz gives δ = {delta:.4g} Hz and damping ratio {zeta:.3g} "
            f"(a peak needs 0 < ζ < 1 and δ inside {response.band[0]:.4g}-{response.band[1]:.4g} Hz)"
        )
    if not uncertainty <= MAX_RELATIVE_UNCERTAINTY * delta:
        raise LogError(
            f"the log is too noisy to tell a resonance in joint '{joint}' ({what}): δ = {delta:.4g} Hz "
            f"± {uncertainty:.3g} Hz, more than {100 * MAX_RELATIVE_UNCERTAINTY:g} %"
        )
    return ModeEstimate(delta, uncertainty, peak_frequency, zeta, float(amplitude[k]))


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

    Args:
        log: The validated chirp log.
        oversample: Zero-padding factor of the spectra.

    Returns:
        The combined and per-joint estimates with the flags of :class:`IdentificationResult`.

    Raises:
        LogError: The response is flat (no peak), or no modal fit explains the peak (too noisy).
    """
    response = frequency_response(log, oversample)
    f = response.frequency
    smooth = np.apply_along_axis(
        lambda a: np.convolve(a, np.ones(oversample) / oversample, mode="same"), 0, response.amplitude
    )
    firsts: list[ModeEstimate] = []
    seconds: list[ModeEstimate | None] = []
    warnings: list[str] = []
    for j, joint in enumerate(log.joint_names):
        contrast = float(np.max(smooth[:, j]) / max(np.min(smooth[:, j]), 1e-300))
        if contrast < MIN_PEAK_CONTRAST:
            raise LogError(
                f"flat response of joint '{joint}': the largest amplitude is {contrast:.3g} times the "
                f"smallest over {response.band[0]:.4g}-{response.band[1]:.4g} Hz (a peak needs "
                f"{MIN_PEAK_CONTRAST:g}); no resonance peak"
            )
        k = int(np.argmax(smooth[:, j]))
        k = max(k - oversample, 0) + int(np.argmax(response.amplitude[max(k - oversample, 0) : k + oversample, j]))
        first = _estimate(response, j, k, joint, "δ₁", oversample)
        firsts.append(first)
        seconds.append(_second_mode(response, smooth[:, j], j, joint, first, oversample))
    delta1 = _combine(firsts)
    found = [s for s in seconds if s is not None]
    delta2 = _combine(found) if found else None

    values = np.array([e.frequency for e in firsts])
    sigmas = np.array([e.uncertainty for e in firsts])
    spread = np.abs(values[:, None] - values[None, :])
    joint_sigma = np.sqrt(sigmas[:, None] ** 2 + sigmas[None, :] ** 2)
    disagree = bool(np.any((spread > 3.0 * joint_sigma) & (spread > 0.01 * delta1.frequency)))
    if disagree:
        listing = ", ".join(f"{n} {e.frequency:.4g} Hz" for n, e in zip(log.joint_names, firsts, strict=True))
        warnings.append(f"the joints disagree on δ₁ by more than 3σ and 1 %: {listing}")
    half = delta1.damping_ratio * delta1.frequency
    at_edge = bool(delta1.frequency - half <= f[0] or delta1.frequency + half >= f[-1])
    if at_edge:
        warnings.append(
            f"δ₁ = {delta1.frequency:.4g} Hz: its half-power band reaches the edge of the swept band "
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
        per_joint=tuple(zip(log.joint_names, firsts, seconds, strict=True)),
        response=response,
        joints_disagree=disagree,
        peak_at_band_edge=at_edge,
        too_short=too_short,
        too_noisy=too_noisy,
        warnings=tuple(warnings),
    )


def _second_mode(
    response: FrequencyResponse,
    smooth: NDArray[np.float64],
    j: int,
    joint: str,
    first: ModeEstimate,
    oversample: int,
) -> ModeEstimate | None:
    """The most prominent further peak above 1.5 δ₁, clear of the band's upper edge, or None."""
    f = response.frequency
    peaks, props = signal.find_peaks(np.log(np.maximum(smooth, 1e-300)), prominence=np.log(2.0))
    candidates = (f[peaks] > 1.5 * first.frequency) & (f[peaks] < 0.95 * response.band[1])
    if not np.any(candidates):
        return None
    best = peaks[candidates][np.argmax(props["prominences"][candidates])]
    try:
        estimate = _estimate(response, j, int(best), joint, "δ₂", oversample)
    except LogError:
        return None
    if estimate.uncertainty > 0.05 * estimate.frequency or estimate.frequency < 1.5 * first.frequency:
        return None
    return estimate
