"""``hop-designer resonance``: δ₁, δ₂ and the mode shapes of the clamped robot from its model."""

from __future__ import annotations

import argparse

import numpy as np

import robot
from app.commands._posture import add_posture_arguments, designer_posture
from core.resonance.model import resonance_frequencies

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "resonance"
HELP = "Print the resonance frequencies δ₁, δ₂ of the clamped robot (feet fixed, motors locked) at a posture."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``resonance``."""
    parser.add_argument("--robot", default=robot.DEFAULT_ROBOT, help="robot name or robot.toml path")
    add_posture_arguments(parser)


def run(args: argparse.Namespace) -> int:
    """Compute and print the modes; 0 when every mode is stable, 1 otherwise."""
    r = robot.load(args.robot)
    com_x, z0, source = designer_posture(r, args)
    result = resonance_frequencies(r, z0=z0, com_x=com_x)
    model = result.model
    q = ", ".join(f"{s.role} {v:+.4f}" for s, v in zip(r.sagittal_joints, model.q_sag, strict=True))
    print(f"robot {r.name}: {r.total_mass:.3f} kg, feet clamped, legs in sync, motors locked")
    print(f"posture ({source}): CoM x {result.com[0]:.4f} m, z {result.com[1]:.4f} m; q_sag [rad] {q}")
    back, front = r.sole_x
    if not back - 1e-9 <= com_x <= front + 1e-9:  # the posture asked for (its FK agrees to the IK's tolerance)
        print(
            f"note: CoM x {com_x:.4f} m lies outside the sole [{back:.3f}, {front:.3f}] m: the robot would tip "
            "over there; the clamped-feet model gives its modes all the same"
        )
    for role, joints, ks in zip(model.coordinates, model.joints, model.stiffnesses, strict=True):
        springs = ", ".join(f"{j} {k:g}" for j, k in zip(joints, ks, strict=True))
        print(f"springs ({role}) [N m/rad]: {springs}")
    print(f"gravity stiffness G [N m/rad]: {np.array2string(model.gravity_stiffness, precision=3)}")
    stable = True
    for i, mode in enumerate(result.modes, start=1):
        shape = mode.describe(model.coordinates)
        if mode.stable:
            print(f"δ{i} = {mode.frequency:.4f} Hz   (λ = {mode.eigenvalue:.5g} 1/s², mode: {shape})")
        else:
            stable = False
            print(f"δ{i}: UNSTABLE, λ = {mode.eigenvalue:.5g} 1/s² ≤ 0: the springs do not hold the posture ({shape})")
    return 0 if stable else 1
