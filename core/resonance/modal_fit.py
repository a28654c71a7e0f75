"""Frequency response of a chirp log and the second-order modal fit of its resonance peaks.

1. The excitation x(t) is the logged ``excitation`` column, or, when absent, a unit chirp
   sin(2π ∫ f dt) rebuilt from the ``frequency`` column (this assumes a constant excitation
   amplitude over the sweep).
2. The frequency response H(f) = S_xy / S_xx of every deflection is estimated with
   :func:`scipy.signal.csd` and :func:`scipy.signal.welch` over one boxcar segment spanning the
   whole (zero-padded) log. For a test that starts at rest this is the exact ratio of the two
   spectra, whatever the sweep rate (no bias of the envelope read against the instantaneous
   frequency).
3. Around a peak, the modal model H_j(s) = (b₀ⱼ + b₁ⱼs + b₂ⱼs²) / (s² + a₁s + a₀) is fitted to
   the complex H by Sanathanan–Koerner iterations (SNR-weighted least squares). Every joint of a
   linear structure shares the poles of a mode, so the joints are fitted together with one
   denominator, each joint weighted by the inverse of its own residual level: a joint the mode
   barely moves (whose response near the peak is mostly noise) then adds little to δ and cannot
   drag it. δ = √a₀ / 2π, with a 1σ uncertainty from the fit's covariance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import fft, integrate

from core.resonance.chirp_log import ChirpLog
from robot.errors import LogError

__all__ = [
    "OVERSAMPLE",
    "FrequencyResponse",
    "ModalFit",
    "ModeEstimate",
    "NoPeak",
    "deflection_envelope",
    "fit_modal",
    "fit_window",
    "frequency_response",
    "mode_at",
]

#: Zero-padding factor of the spectra (bins per independent bin 1/T).
OVERSAMPLE = 8
#: Amplitude ratio bounding the fitted region around a peak (half amplitude: ±√3 ζδ).
FIT_LEVEL = 0.5
#: Smallest half-width of the fitted region, in independent bins 1/T.
MIN_FIT_HALF_WIDTH = 4
#: Relative 1σ uncertainty above which the estimate is refused.
MAX_RELATIVE_UNCERTAINTY = 0.2
#: Smallest significance (resonant amplitude over residual) of a joint's own fit whose δ is trusted.
MIN_SIGNIFICANCE = 10.0


@dataclass(frozen=True)
class ModalFit:
    """The modal model fitted to J joints around one peak.

    Attributes:
        wn: Natural angular frequency ωₙ [rad/s] (nan when the fit gives no resonance).
        sigma: 1σ uncertainty of ``wn`` [rad/s] (inf when the fit gives no resonance).
        zeta: Damping ratio [-].
        significance: Per joint, shape (J,): the amplitude at ωₙ of the resonant part of the
            model, |H_j(iωₙ) − b₂ⱼ|, over the rms of that joint's residual (both whitened by
            √S_xx), see :attr:`ModeEstimate.significance`.
    """

    wn: float
    sigma: float
    zeta: float
    significance: NDArray[np.float64]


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
        significance: How far the mode stands out of the fit's residual in the reference joint: the
            amplitude at δ of the resonant part of the fitted model (without its constant
            background) over the rms residual of the fit, both in √S_xx-whitened units. Below
            :data:`MIN_SIGNIFICANCE` the joint's δ is not trusted to be compared with others.
    """

    frequency: float
    uncertainty: float
    peak_frequency: float
    damping_ratio: float
    peak_amplitude: float
    significance: float = float("inf")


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
    from scipy import signal  # about 0.6 s to import: only the identification needs it

    options = {"fs": fs, "window": "boxcar", "nperseg": n, "nfft": nfft, "detrend": "constant", "axis": 0}
    f, pxx = signal.welch(x, **options)
    _, pxy = signal.csd(x[:, None], log.deflections, **options)
    band = (float(np.min(log.frequency)), float(np.max(log.frequency)))
    if not band[1] > band[0]:
        raise LogError(f"the frequency column is constant at {band[0]:.6g} Hz: no sweep to identify from")
    inside = (f >= band[0]) & (f <= band[1]) & (f > 0.0)
    if not np.any(pxx[inside] > 0.0):
        raise LogError(
            f"the {method} holds no power in the swept band {band[0]:.6g}-{band[1]:.6g} Hz "
            f"(it is {'constant' if np.ptp(x) == 0.0 else 'outside the band'}): nothing excited the robot"
        )
    if np.count_nonzero(inside) < 8:
        raise LogError(
            f"the swept band {band[0]:.6g}-{band[1]:.6g} Hz holds {np.count_nonzero(inside)} frequency "
            "bins; at least 8 are needed (log longer, or sweep wider)"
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
    up-sweep). It is shown for comparison only; the identification does not use it.
    """
    from scipy import signal

    centred = log.deflections - np.mean(log.deflections, axis=0)
    return np.abs(signal.hilbert(centred, axis=0))


def fit_modal(
    w: NDArray[np.float64], h: NDArray[np.complex128], weight: NDArray[np.float64], oversample: int
) -> ModalFit:
    """Fit H_j = (b₀ⱼ + b₁ⱼs + b₂ⱼs²)/(s² + a₁s + a₀) on s = iw, one denominator for all joints.

    Args:
        w: Angular frequencies [rad/s], shape (F,).
        h: Complex responses, shape (F,) or (F, J).
        weight: Per-bin weight (√ of the excitation power), shape (F,).
        oversample: Zero-padding factor (bins per independent bin), to scale the covariance.

    Returns:
        ωₙ, σ(ωₙ), ζ and each joint's significance; ωₙ = nan, σ = inf when the fit gives no resonance.
    """
    h = h.reshape(w.size, -1)
    joints = h.shape[1]
    s = 1j * w
    own = np.column_stack([-np.ones_like(s), -1j * np.ones_like(s), -s, -1j * s, -(s**2), -1j * s**2])
    denominator = np.ones_like(s)
    # Joint weights: first the inverse of each joint's largest amplitude, then of its residual level.
    level = np.maximum(np.max(np.abs(h), axis=0), 1e-300)
    a0 = a1 = 0.0
    for _ in range(12):
        scale = weight / np.abs(denominator)
        design = np.zeros((joints * w.size, 2 + 6 * joints), dtype=complex)
        rhs = np.zeros(joints * w.size, dtype=complex)
        for j in range(joints):
            rows = slice(j * w.size, (j + 1) * w.size)
            row_scale = scale / level[j]
            design[rows, 0] = h[:, j] * row_scale
            design[rows, 1] = h[:, j] * s * row_scale
            design[rows, 2 + 6 * j : 8 + 6 * j] = own * row_scale[:, None]
            rhs[rows] = -(s**2) * h[:, j] * row_scale
        real_design = np.vstack([design.real, design.imag])
        target = np.concatenate([rhs.real, rhs.imag])
        params = np.linalg.lstsq(real_design, target, rcond=None)[0]
        a0, a1 = float(params[0]), float(params[1])
        residual = (rhs - design @ params).reshape(joints, w.size)
        rms = np.sqrt(np.mean(np.abs(residual) ** 2, axis=1)) * level
        previous_level = level
        level = np.maximum(rms, 1e-12 * np.max(rms) + 1e-300) if joints > 1 else level
        previous = denominator
        denominator = s**2 + a1 * s + a0
        converged = np.max(np.abs(denominator - previous) / np.abs(denominator)) < 1e-7
        if converged and np.allclose(level, previous_level, rtol=1e-2):
            break
    failed = ModalFit(float("nan"), float("inf"), float("nan"), np.zeros(joints))
    if not (a0 > 0.0 and np.isfinite(a0) and np.isfinite(a1)):
        return failed
    flat_residual = target - real_design @ params
    dof = max(real_design.shape[0] - real_design.shape[1], 1)
    variance = float(flat_residual @ flat_residual) / dof * oversample
    try:
        covariance = variance * np.linalg.inv(real_design.T @ real_design)
    except np.linalg.LinAlgError:
        return failed
    wn = float(np.sqrt(a0))
    sigma = float(np.sqrt(max(covariance[0, 0], 0.0))) / (2.0 * wn)
    # Significance: the resonant part N/D − b₂ at ωₙ, (b₀ − b₂a₀ + iωₙ(b₁ − b₂a₁)) / (ia₁ωₙ), against
    # the rms residual, both whitened by √S_xx.
    b = (params[2::2] + 1j * params[3::2]).reshape(joints, 3)
    denominator = s**2 + a1 * s + a0
    model = (b[:, 0, None] + b[:, 1, None] * s + b[:, 2, None] * s**2) / denominator
    rms = np.sqrt(np.mean(np.abs(weight * (h.T - model)) ** 2, axis=1))
    resonant = np.abs(b[:, 0] - b[:, 2] * a0 + 1j * wn * (b[:, 1] - b[:, 2] * a1)) / max(abs(a1) * wn, 1e-300)
    significance = resonant * float(np.interp(wn, w, weight)) / np.maximum(rms, 1e-300)
    return ModalFit(wn, sigma, a1 / (2.0 * wn), significance)


class NoPeak(Exception):
    """A candidate peak that the modal fit does not confirm (the reason is the message)."""


def fit_window(response: FrequencyResponse, j: int, k: int, oversample: int) -> slice:
    """Bins fitted around the peak at bin ``k`` of joint ``j``.

    The contiguous region above half the peak amplitude (within f/1.5..1.5 f), at least
    ±``MIN_FIT_HALF_WIDTH`` independent bins.
    """
    f = response.frequency
    amplitude = response.amplitude[:, j]
    lo = k
    while lo > 0 and amplitude[lo - 1] >= FIT_LEVEL * amplitude[k] and f[lo - 1] > f[k] / 1.5:
        lo -= 1
    hi = k
    while hi < f.size - 1 and amplitude[hi + 1] >= FIT_LEVEL * amplitude[k] and f[hi + 1] < 1.5 * f[k]:
        hi += 1
    half = MIN_FIT_HALF_WIDTH * oversample
    return slice(max(min(lo, k - half), 0), min(max(hi, k + half), f.size - 1) + 1)


def _peak_frequency(response: FrequencyResponse, j: int, k: int) -> float:
    """Frequency of the amplitude peak at bin ``k`` of joint ``j``, by parabolic interpolation of log |H|."""
    f = response.frequency
    amplitude = response.amplitude[:, j]
    if 0 < k < f.size - 1 and np.all(amplitude[k - 1 : k + 2] > 0.0):  # a zero beside it: no parabola in log |H|
        la, lb, lc = np.log(amplitude[k - 1 : k + 2])
        curvature = la - 2.0 * lb + lc
        offset = float(np.clip(0.5 * (la - lc) / curvature, -1.0, 1.0)) if curvature < 0.0 else 0.0
        return float(f[k] + offset * (f[1] - f[0]))
    return float(f[k])


def mode_at(
    response: FrequencyResponse, joints: list[int], peaks: list[int], window: slice, oversample: int, reference: int = 0
) -> ModeEstimate:
    """Fit the mode seen at bins ``peaks`` of ``joints`` over ``window``, with one shared denominator.

    The peak frequency and amplitude reported are those of ``joints[reference]``.

    Raises:
        NoPeak: The fit gives no resonance (δ outside the band, ζ outside (0, 1)) or is too noisy.
    """
    f = response.frequency
    h = response.response[window][:, joints]
    weight = np.sqrt(response.excitation_power[window])
    fit = fit_modal(2.0 * np.pi * f[window], h, weight, oversample)
    delta, uncertainty, zeta = fit.wn / (2.0 * np.pi), fit.sigma / (2.0 * np.pi), fit.zeta
    peak_frequency = _peak_frequency(response, joints[reference], peaks[reference])
    if not (np.isfinite(delta) and 0.0 < zeta < 1.0 and response.band[0] <= delta <= response.band[1]):
        raise NoPeak(
            f"the modal fit of the peak at {peak_frequency:.4g} Hz gives δ = {delta:.4g} Hz, damping ratio "
            f"{zeta:.3g} (a resonance needs 0 < ζ < 1 and δ inside the band)"
        )
    if not uncertainty <= MAX_RELATIVE_UNCERTAINTY * delta:
        raise NoPeak(
            f"too noisy: the peak at {peak_frequency:.4g} Hz gives δ = {delta:.4g} ± {uncertainty:.3g} Hz, "
            f"more than {100 * MAX_RELATIVE_UNCERTAINTY:g} %"
        )
    peak_amplitude = float(response.amplitude[peaks[reference], joints[reference]])
    return ModeEstimate(delta, uncertainty, peak_frequency, zeta, peak_amplitude, float(fit.significance[reference]))
