"""``hop-designer identify``: δ₁ (and δ₂) from a chirp experiment log, with an optional plot."""

from __future__ import annotations

import argparse
from pathlib import Path

from core.resonance.chirp_log import read_chirp_log
from core.resonance.identify import IdentificationResult, identify_resonance

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "identify"
HELP = "Identify the resonance frequency δ₁ (and δ₂ if the sweep reaches it) from a chirp log CSV."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``identify``."""
    parser.add_argument("log", help="chirp log CSV (time, frequency, [excitation], <joint>_deflection...)")
    parser.add_argument("--plot", metavar="PNG", help="write the amplitude against frequency with the peaks marked")


def plot(result: IdentificationResult, path: str | Path) -> Path:
    """Write a PNG of |H| against frequency per joint with δ₁ (and δ₂) marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    response = result.response
    figure, axes = plt.subplots(figsize=(8, 4.5), dpi=100)
    for j, joint in enumerate(response.joint_names):
        axes.semilogy(response.frequency, response.amplitude[:, j], lw=1.0, label=joint)
    for name, mode in (("δ₁", result.delta1), ("δ₂", result.delta2)):
        if mode is not None:
            axes.axvline(mode.frequency, color="k", ls="--", lw=0.8)
            axes.axvspan(mode.frequency - mode.uncertainty, mode.frequency + mode.uncertainty, color="k", alpha=0.1)
            axes.plot([mode.peak_frequency], [mode.peak_amplitude], "kv")
            axes.annotate(
                f"{name} = {mode.frequency:.4f} ± {mode.uncertainty:.4f} Hz",
                (mode.frequency, mode.peak_amplitude),
                textcoords="offset points",
                xytext=(6, 6),
            )
    axes.set_xscale("log")
    axes.set_xlabel("frequency [Hz]")
    unit = "rad per excitation unit" if response.method == "excitation" else "rad per unit chirp"
    axes.set_ylabel(f"deflection amplitude |H| [{unit}]")
    axes.set_title(f"chirp identification ({response.method})")
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=8)
    figure.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path)
    plt.close(figure)
    return path


def run(args: argparse.Namespace) -> int:
    """Identify and print; 0 on success."""
    log = read_chirp_log(args.log)
    result = identify_resonance(log)
    band = result.response.band
    print(f"log {args.log}: {log.time.size} samples, {log.duration:g} s, sweep {band[0]:.4g}-{band[1]:.4g} Hz")
    print(f"method: frequency response relative to the {result.response.method}")
    d1 = result.delta1
    print(
        f"δ1 = {d1.frequency:.4f} ± {d1.uncertainty:.4f} Hz (amplitude peak {d1.peak_frequency:.4f} Hz, ζ {d1.damping_ratio:.3f})"
    )
    if result.delta2 is not None:
        d2 = result.delta2
        print(f"δ2 = {d2.frequency:.4f} ± {d2.uncertainty:.4f} Hz (amplitude peak {d2.peak_frequency:.4f} Hz)")
    else:
        print(f"δ2: not in the sweep (no second resonance below {band[1]:.4g} Hz)")
    for joint, first, second in result.per_joint:
        extra = f", δ2 {second.frequency:.4f} ± {second.uncertainty:.4f} Hz" if second is not None else ""
        print(f"  {joint}: δ1 {first.frequency:.4f} ± {first.uncertainty:.4f} Hz{extra}")
    for warning in result.warnings:
        print(f"warning: {warning}")
    if args.plot:
        print(f"plot: {plot(result, args.plot)}")
    return 0
