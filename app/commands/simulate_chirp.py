"""``hop-designer simulate-chirp``: a simulated chirp test of the clamped robot, written as a log."""

from __future__ import annotations

import argparse

import robot
from app.commands._design_args import real, whole
from app.commands._posture import add_posture_arguments, designer_posture
from core.resonance.chirp_log import write_chirp_log
from core.resonance.chirp_sim import ChirpExperiment, simulate_chirp

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "simulate-chirp"
HELP = "Simulate the clamped robot shaken vertically by a chirp (0.25 to 8 Hz) and write the log CSV."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``simulate-chirp``."""
    d = ChirpExperiment()
    parser.add_argument("--out", required=True, help="log CSV to write")
    parser.add_argument("--robot", default=robot.DEFAULT_ROBOT, help="robot name or robot.toml path")
    add_posture_arguments(parser)
    parser.add_argument(
        "--duration", type=real("duration"), default=d.duration, help=f"sweep duration [s] ({d.duration:g})"
    )
    parser.add_argument(
        "--f-start", type=real("f-start"), default=d.f_start, help=f"start frequency [Hz] ({d.f_start:g})"
    )
    parser.add_argument("--f-stop", type=real("f-stop"), default=d.f_stop, help=f"end frequency [Hz] ({d.f_stop:g})")
    parser.add_argument("--sweep", choices=("logarithmic", "linear"), default=d.sweep, help="sweep law")
    parser.add_argument(
        "--amplitude",
        type=real("amplitude"),
        default=d.amplitude,
        help=f"platform acceleration [m/s²] ({d.amplitude:g})",
    )
    parser.add_argument(
        "--noise", type=real("noise"), default=d.noise, help=f"deflection noise std [rad] ({d.noise:g})"
    )
    parser.add_argument(
        "--damping", type=real("damping"), default=d.damping, help=f"modal damping ratio ({d.damping:g})"
    )
    parser.add_argument("--sample-rate", type=real("sample-rate"), default=d.sample_rate, help="logging rate [Hz]")
    parser.add_argument("--seed", type=whole("seed"), default=d.seed, help="noise seed")
    parser.add_argument(
        "--simulator",
        choices=("full", "linear"),
        default="full",
        help="full: Pinocchio constrained forward dynamics; linear: the linearised model (fast)",
    )


def run(args: argparse.Namespace) -> int:
    """Simulate and write the log."""
    experiment = ChirpExperiment(
        f_start=args.f_start,
        f_stop=args.f_stop,
        duration=args.duration,
        sweep=args.sweep,
        amplitude=args.amplitude,
        damping=args.damping,
        noise=args.noise,
        sample_rate=args.sample_rate,
        seed=args.seed,
    )
    r = robot.load(args.robot)
    com_x, z0, _source = designer_posture(r, args)
    q_sag = r.inverse_kinematics(com_x, z0)
    log = simulate_chirp(r, q_sag, experiment, simulator=args.simulator)
    path = write_chirp_log(args.out, log)
    print(
        f"wrote {path}: {log.time.size} samples over {log.duration:g} s, {experiment.sweep} chirp "
        f"{experiment.f_start:g}-{experiment.f_stop:g} Hz, joints {', '.join(log.joint_names)}"
    )
    return 0
