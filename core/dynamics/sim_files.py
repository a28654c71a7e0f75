"""``sim.csv`` and ``sim.json``: a simulated motion and its summary, as files.

* ``sim.csv``: one row per reference sample: ``time`` [s], ``base_x, base_y, base_z`` [m], ``base_pitch``
  [rad], ``com_x, com_y, com_z`` [m], then per actuated joint ``<joint>`` (link angle) and
  ``<joint>_motor`` (motor angle) [rad], per spring ``<joint>_deflection`` (link − motor) [rad] and
  ``<joint>_energy`` [J], per foot ``<side>_grf_x, _y, _z`` [N] (force of the floor on the foot, world
  axes) and ``<side>_contact`` (0 or 1), then ``zmp_x, zmp_y`` [m] of the contact forces (empty where
  no foot is loaded).
* ``sim.json``: the summary (:class:`core.dynamics.sim_summary.SimulationSummary`) with its units, the
  simulation settings and step, the column units, and where the references came from.
"""

from __future__ import annotations

import dataclasses
import json
import math
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from core.dynamics.simulator import SimulationResult
    from robot import Robot, SimulationSettings

__all__ = ["SIM_FILES", "render_simulation"]

#: The files of a simulation, in the order they are written.
SIM_FILES: tuple[str, ...] = ("sim.csv", "sim.json")


def _numbers(values: np.ndarray) -> list[str]:
    return ["" if math.isnan(x) else repr(x) for x in np.asarray(values, dtype=float).tolist()]


def _columns(result: SimulationResult, robot: Robot) -> tuple[list[str], list[np.ndarray]]:
    names: list[str] = ["time", "base_x", "base_y", "base_z", "base_pitch", "com_x", "com_y", "com_z"]
    values: list[np.ndarray] = [result.t, *result.base_position.T, result.base_pitch, *result.com.T]
    for j, joint in enumerate(result.joint_names):
        names += [joint, f"{joint}_motor"]
        values += [result.link_positions[:, j], result.motor_positions[:, j]]
    for i, spring in enumerate(result.compliant_names):
        names += [f"{spring}_deflection", f"{spring}_energy"]
        values += [result.deflection[:, i], result.elastic_energy[:, i]]
    for k, leg in enumerate(robot.legs):
        names += [f"{leg.side}_grf_{axis}" for axis in "xyz"] + [f"{leg.side}_contact"]
        values += [*result.grf[:, k].T, result.contact[:, k].astype(float)]
    names += ["zmp_x", "zmp_y"]
    values += [result.zmp[:, 0], result.zmp[:, 1]]
    return names, values


def render_simulation(
    result: SimulationResult, robot: Robot, settings: SimulationSettings, source: dict[str, Any]
) -> dict[str, bytes]:
    """Return ``sim.csv`` and ``sim.json`` as bytes, keyed by file name.

    Args:
        result: The simulation.
        robot: The robot it ran on.
        settings: The simulation settings it used.
        source: Where the references came from (e.g. the preset and parameters, or the export directory).
    """
    names, values = _columns(result, robot)
    columns = [_numbers(v) for v in values]
    for contact in (i for i, n in enumerate(names) if n.endswith("_contact")):
        columns[contact] = [str(int(float(x))) for x in columns[contact]]
    rows = [",".join(names)] + [",".join(fields) for fields in zip(*columns, strict=True)]
    units = {
        "time": "s", "base_x/y/z": "m", "base_pitch": "rad", "com_x/y/z": "m", "<joint>": "rad (link angle)",
        "<joint>_motor": "rad (motor angle)", "<joint>_deflection": "rad (link − motor)", "<joint>_energy": "J",
        "<side>_grf_x/y/z": "N (floor on foot, world axes)", "<side>_contact": "0/1", "zmp_x/y": "m (empty: unloaded)",
    }  # fmt: skip
    meta = {
        "format": "hop-designer simulation",
        "summary": result.summary.to_dict(),
        "columns": names,
        "units": units,
        "settings": {
            f.name: dict(getattr(settings, f.name)) if f.name == "torque_limits" else getattr(settings, f.name)
            for f in dataclasses.fields(settings)
        },
        "robot": {"name": robot.name, "description": str(robot.description_path)},
        "source": source,
    }
    text = json.dumps(meta, indent=2, ensure_ascii=False, allow_nan=False, default=float)
    return {"sim.csv": ("\n".join(rows) + "\n").encode(), "sim.json": (text + "\n").encode()}
