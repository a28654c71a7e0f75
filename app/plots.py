"""The uPlot charts: CoM, ZMP against the polygon, vertical GRF, joint angles, springs, and the feasibility map.

The ZMP, GRF, deflection and energy charts carry a last "simulated" series (the MuJoCo simulation of the design,
:mod:`app.simulated`), NaN until the simulation is drawn with :meth:`Plots.draw_simulated`.

Every time chart carries a vertical marker at the playback time, drawn as an extra series with two
points at that time (uPlot's JSON configuration has no marker of its own).

Gaps: viser sends each series as a Float64Array, so a gap is NaN, never JSON null; uPlot breaks a line
only at null and joins the points either side of NaN. The ZMP and the support polygon's edges exist in
support only, so they are drawn as points (no line): nothing is drawn across a flight phase. The true
vertical GRF is zero in flight (no contact), so it is drawn as such.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import viser
import viser.uplot as up
from numpy.typing import NDArray

from app.compute import DesignView
from core.dynamics import SimulationResult

__all__ = ["FeasibilityMap", "Plots", "TimeChart"]

_MAX_POINTS = 500
_MARKER = up.Series(label="now", stroke="#888", width=1.5, spanGaps=False)
_X_SCALE: dict[str, up.Scale] = {"x": {"time": False, "auto": True}}
#: Colour of the simulated series.
SIMULATED = "#1f9e89"

Array = NDArray[np.float64]


class TimeChart:
    """One chart of series against time, with its playback marker (it keeps the data to move the marker).

    Args:
        handle: The uPlot handle.

    Attributes:
        t: Time of the data [s] (decimated).
        ys: The series' values.
    """

    __slots__ = ("_range", "handle", "t", "ys")

    def __init__(self, handle: viser.GuiUplotHandle, n_series: int) -> None:
        self.handle = handle
        self.t: Array = np.zeros(2)
        self.ys: tuple[Array, ...] = tuple(np.zeros(2) for _ in range(n_series))
        self._range: tuple[float, float] | None = None

    def set_data(self, t: Array, ys: Sequence[Array], marker_t: float) -> None:
        """Replace the data (and redraw the marker at ``marker_t`` [s])."""
        self.t = np.asarray(t, dtype=float)
        self.ys = tuple(np.asarray(y, dtype=float) for y in ys)
        lo, hi = _y_range(self.ys)
        # A fixed y range: uPlot's autoscale breaks on a series that is all NaN (no true dynamics yet).
        # Sent only when it changes (each assignment is a message to every client).
        if self._range != (lo, hi):
            self._range = (lo, hi)
            self.handle.scales = {**_X_SCALE, "y": {"auto": False, "range": (lo, hi)}}
        self.draw_marker(marker_t)

    def draw_marker(self, marker_t: float) -> None:
        """Send the data with the marker at ``marker_t`` [s]."""
        self.handle.data = _with_marker(self.t, self.ys, marker_t)


def _y_range(ys: Sequence[Array]) -> tuple[float, float]:
    """The finite values' range with a 5 % margin; (0, 1) when there is none."""
    finite = [y[np.isfinite(y)] for y in ys]
    values = np.concatenate(finite) if finite else np.zeros(0)
    if not values.size:
        return 0.0, 1.0
    lo, hi = float(values.min()), float(values.max())
    pad = 0.05 * (hi - lo) if hi > lo else max(1e-3, 0.05 * abs(hi))
    return lo - pad, hi + pad


def _with_marker(t: Array, ys: Sequence[Array], marker_t: float) -> tuple[Array, ...]:
    if len(t) == 0:
        return (np.zeros(2), *(np.zeros(2) for _ in ys), np.zeros(2))
    lo, hi = _y_range(ys)
    tm = float(np.clip(marker_t, t[0], t[-1]))
    k = int(np.searchsorted(t, tm))
    t_out = np.insert(t, k, [tm, tm])
    ys_out = []
    for y in ys:
        neighbour = y[min(k, len(y) - 1)]
        ys_out.append(np.insert(y, k, [neighbour, neighbour]))
    marker = np.full(len(t_out), np.nan)
    marker[k], marker[k + 1] = lo, hi
    return (t_out, *ys_out, marker)


def _series(label: str, color: str, points: bool, planned: bool = False) -> up.Series:
    """A series; ``planned`` ones are drawn first and bolder (dashed lines, big hollow dots), the true ones on top."""
    if points:  # support-only data: dots, so that no line spans a flight phase
        if planned:
            return up.Series(
                label=label, stroke=color, width=0, points={"show": True, "size": 8, "width": 1.5, "fill": "#fff"}
            )
        return up.Series(label=label, stroke=color, width=0, points={"show": True, "size": 3, "fill": color})
    if planned:
        return up.Series(label=label, stroke=color, width=3.0, dash=(8.0, 5.0))
    return up.Series(label=label, stroke=color, width=1.5)


def _chart(
    gui: viser.GuiApi,
    title: str,
    labels: Sequence[tuple[str, str]],
    y_label: str,
    points: bool = False,
    planned: int = 0,
) -> TimeChart:
    """A time chart; its first ``planned`` series are the plan's (drawn bolder, under the true ones)."""
    series = (
        up.Series(label="t [s]"),
        *(_series(label, color, points, k < planned) for k, (label, color) in enumerate(labels)),
    )
    empty = np.zeros(2)
    handle = gui.add_uplot(
        data=(empty,) * (len(labels) + 2),
        series=(*series, _MARKER),
        title=title,
        scales=_X_SCALE,
        axes=({"label": "t [s]"}, {"label": y_label}),
        aspect=1.6,
    )
    return TimeChart(handle, len(labels))


class Plots:
    """The time charts of one design.

    Args:
        gui: Where to add them.
        sagittal_labels: Legend of the three sagittal joints, e.g. ("ankle", "knee", "hip").
    """

    def __init__(self, gui: viser.GuiApi, sagittal_labels: Sequence[str] = ("ankle q1", "knee q2", "hip q3")) -> None:
        self.clock = gui.add_html(_clock_html(0.0, "rest"))
        self.com = _chart(gui, "CoM", (("com_x [m]", "#d62728"), ("com_z [m]", "#1f77b4")), "m")
        self.zmp = _chart(
            gui,
            "ZMP and support polygon",
            (
                ("zmp planned [m]", "#d62728"),
                ("zmp true [m]", "#1f3fd4"),
                ("back [m]", "#999"),
                ("front [m]", "#555"),
                ("zmp simulated [m]", SIMULATED),
            ),
            "x [m]",
            points=True,
            planned=1,
        )
        self.grf = _chart(
            gui,
            "Vertical GRF",
            (("planned [N]", "#d62728"), ("true [N]", "#1f3fd4"), ("simulated [N]", SIMULATED)),
            "N",
            planned=1,
        )
        colors = ("#2ca02c", "#9467bd", "#ff7f0e")
        self.joints = _chart(
            gui, "Sagittal joints", tuple(zip([f"{n} [rad]" for n in sagittal_labels], colors, strict=True)), "rad"
        )
        self.trunk = _chart(gui, "Trunk pitch (from the references)", (("pitch [deg]", "#17becf"),), "deg")
        self.springs = _chart(
            gui,
            "Spring deflection",
            (("max |deflection| [rad]", "#8c564b"), ("simulated [rad]", SIMULATED)),
            "rad",
        )
        self.energy = _chart(
            gui, "Elastic energy", (("elastic energy [J]", "#e377c2"), ("simulated [J]", SIMULATED)), "J"
        )
        self.charts = (self.com, self.zmp, self.grf, self.joints, self.trunk, self.springs, self.energy)
        self.marker_t = 0.0

    def draw(self, view: DesignView, marker_t: float, simulated: SimulationResult | None = None) -> None:
        """Draw every chart for ``view`` with the marker at ``marker_t`` [s] (and its simulation, if given)."""
        self.marker_t = marker_t
        s = view.samples
        idx = _decimation(len(s))
        sim = _simulated_series(view, simulated, idx)
        t = s.t[idx]
        self.com.set_data(t, (s.com_x[idx], s.com_z[idx]), marker_t)
        back = np.where(s.in_contact, s.foot_x + view.params.sole_x[0], np.nan)[idx]
        front = np.where(s.in_contact, s.foot_x + view.params.sole_x[1], np.nan)[idx]
        dyn = view.dynamics
        zmp_true = np.asarray(dyn.zmp_x_true)[idx]
        grf_true = np.where(s.in_contact, np.asarray(dyn.grf_z_true), 0.0)[idx]  # no contact, no force
        self.zmp.set_data(t, (s.zmp_x[idx], zmp_true, back, front, sim[0]), marker_t)
        self.grf.set_data(t, (s.grf_z[idx], grf_true, sim[1]), marker_t)
        sag = view.extra_arrays["q_sagittal"]
        self.joints.set_data(t, tuple(sag[idx, k] for k in range(3)), marker_t)
        arrays = view.extra_arrays
        self.springs.set_data(t, (arrays["deflection_max"][idx], sim[2]), marker_t)
        self.energy.set_data(t, (arrays["elastic_energy"][idx], sim[3]), marker_t)
        pitch = np.degrees(np.asarray(view.refs.base, dtype=float)[:, 2])
        self.trunk.set_data(t, (pitch[np.minimum(idx, len(pitch) - 1)],), marker_t)

    def draw_marker(self, marker_t: float, phase: str = "") -> None:
        """Move the playback marker of every chart to ``marker_t`` [s], and say it (with the ``phase``) above them."""
        self.marker_t = marker_t
        for chart in self.charts:
            chart.draw_marker(marker_t)
        if phase:
            self.clock.content = _clock_html(marker_t, phase)

    def draw_simulated(self, view: DesignView | None, simulated: SimulationResult | None) -> None:
        """Replace the simulated series of the four charts by ``simulated`` of ``view`` (NaN when either is None).

        Nothing is drawn when the charts do not show ``view``'s samples (another design was drawn since).
        """
        charts = (self.zmp, self.grf, self.springs, self.energy)
        if view is None or simulated is None:
            for chart in charts:
                chart.set_data(chart.t, (*chart.ys[:-1], np.full(len(chart.t), np.nan)), self.marker_t)
            return
        idx = _decimation(len(view.samples))
        if not np.array_equal(view.samples.t[idx], self.grf.t):
            return
        for chart, series in zip(charts, _simulated_series(view, simulated, idx), strict=True):
            chart.set_data(chart.t, (*chart.ys[:-1], series), self.marker_t)


def _clock_html(t: float, phase: str) -> str:
    """The line above the charts: where their marker is (the playback's time and phase)."""
    return (
        f'<div class="hop-plot-clock" style="padding:0 0.6em">Marker (grey line) at <b>t = {t:.2f} s</b>, {phase}</div>'
    )


def _simulated_series(
    view: DesignView, simulated: SimulationResult | None, idx: NDArray[np.int64]
) -> tuple[Array, Array, Array, Array]:
    """ZMP x, vertical GRF, largest |deflection| and total energy of the simulation at ``idx`` (NaN without one)."""
    if simulated is None or len(simulated.t) != len(view.samples):
        nan = np.full(len(idx), np.nan)
        return nan, nan, nan, nan
    return (
        simulated.zmp[idx, 0],
        simulated.grf_z[idx],
        np.max(np.abs(simulated.deflection), axis=1)[idx],
        simulated.elastic_energy_total[idx],
    )


def _decimation(n: int) -> NDArray[np.int64]:
    step = max(1, int(np.ceil(n / _MAX_POINTS)))
    idx = np.arange(0, n, step)
    if n and idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


class FeasibilityMap:
    """A scatter chart of feasible and infeasible (z₀, z_d) pairs with the current design marked.

    A cell is feasible when the planner accepts it (T_f derived, the map's δ₁), its z₀ and z_d are
    reachable CoM heights of the robot at x0, and (when the caller checks it) its ankle, knee and hip speeds
    in support with the trunk upright stay within their limits; a cell that plans but breaks those is amber.
    The current design is marked where it is, feasible (gold) or not (red); the note says when the map
    is for another δ₁ than the current design's (a newer change is still being mapped).

    Args:
        gui: Where to add it.
    """

    def __init__(self, gui: viser.GuiApi) -> None:
        series = (
            up.Series(label="z₀ [m]"),
            up.Series(
                label="feasible z_d", stroke="#2ca02c", width=0, points={"show": True, "size": 7, "fill": "#2ca02c"}
            ),
            up.Series(
                label="infeasible z_d", stroke="#d62728", width=0, points={"show": True, "size": 7, "fill": "#f4b6b6"}
            ),
            up.Series(
                label="plans, exceeds speed limits",
                stroke="#b8860b",
                width=0,
                points={"show": True, "size": 7, "fill": "#ffbf00"},
            ),
            up.Series(label="current", stroke="#000", width=0, points={"show": True, "size": 14, "fill": "#ffd700"}),
            up.Series(
                label="current (infeasible)",
                stroke="#000",
                width=0,
                points={"show": True, "size": 14, "fill": "#d62728"},
            ),
        )
        empty = np.zeros(2)
        self.handle = gui.add_uplot(
            data=(empty,) * 6,
            series=series,
            title="Feasibility map (T_f derived, current δ₁)",
            scales=_X_SCALE,
            axes=({"label": "z₀ [m]"}, {"label": "z_d [m]"}),
            aspect=1.2,
        )
        self.note = gui.add_markdown(_MAP_NOTE)
        self.feasible = np.zeros((0, 0), dtype=bool)
        self.within_limits = np.zeros((0, 0), dtype=bool)
        self.z0: Array = np.zeros(0)
        self.z_d: Array = np.zeros(0)
        self.delta_1: float | None = None
        self.current: tuple[float, float] = (float("nan"), float("nan"))
        self.current_feasible = True
        self.current_delta_1: float | None = None

    def mark_current(self, current: tuple[float, float], feasible: bool, delta_1: float) -> None:
        """Mark the current design (z₀, z_d) [m], feasible or not, of δ₁ ``delta_1`` [Hz] on the shown map."""
        self.current, self.current_feasible, self.current_delta_1 = current, feasible, delta_1
        self._send()

    def draw(
        self,
        z0: Array,
        z_d: Array,
        feasible: NDArray[np.bool_],
        delta_1: float,
        within_limits: NDArray[np.bool_] | None = None,
    ) -> None:
        """Draw the grid ``feasible`` (len(z0), len(z_d)) computed for δ₁ = ``delta_1`` [Hz].

        ``within_limits`` (same shape) marks the planned cells whose joint speeds stay within their limits
        (None: all of them); the others are drawn amber.
        """
        self.z0, self.z_d, self.feasible, self.delta_1 = np.asarray(z0), np.asarray(z_d), feasible, delta_1
        self.within_limits = feasible.copy() if within_limits is None else feasible & within_limits
        pad = 0.01
        self.handle.scales = {
            "x": {"time": False, "auto": False, "range": (float(self.z0.min()) - pad, float(self.z0.max()) + pad)},
            "y": {"auto": False, "range": (float(self.z_d.min()) - pad, float(self.z_d.max()) + pad)},
        }
        self._send()

    @property
    def is_previous(self) -> bool:
        """Whether the map is for another δ₁ than the current design's."""
        return (
            self.delta_1 is not None
            and self.current_delta_1 is not None
            and abs(self.delta_1 - self.current_delta_1) > 1e-9
        )

    def _send(self) -> None:
        xs, ys = np.meshgrid(self.z0, self.z_d, indexing="ij")
        x = np.append(xs.ravel(), self.current[0])
        y = np.append(ys.ravel(), np.nan)
        ok = np.append(self.within_limits.ravel(), False)
        bad = np.append(~self.feasible.ravel(), False)
        amber = np.append((self.feasible & ~self.within_limits).ravel(), False)
        order = np.argsort(x, kind="stable")
        cur = np.full(len(x), np.nan)
        cur_bad = np.full(len(x), np.nan)
        (cur if self.current_feasible else cur_bad)[-1] = self.current[1]
        self.handle.data = (
            x[order],
            np.where(ok, y, np.nan)[order],
            np.where(bad, y, np.nan)[order],
            np.where(amber, y, np.nan)[order],
            cur[order],
            cur_bad[order],
        )
        lines = []
        if self.delta_1 is not None:
            lines.append(f"Map for δ₁ = {self.delta_1:.3f} Hz.")
        if self.is_previous:
            lines.append(
                f"**The map is from a previous δ₁ ({self.delta_1:.3f} Hz); the current design has "
                f"δ₁ = {self.current_delta_1:.3f} Hz.**"
            )
        if not self.current_feasible:
            lines.append("The current design (red) is infeasible.")
        self.note.content = " ".join(lines) + "\n\n" + _MAP_NOTE


_MAP_NOTE = (
    "*Green: the planner accepts the pair (T_f derived, the map's δ₁, other values as set), z₀ and z_d are "
    "reachable CoM heights of the robot at x0, and the ankle, knee and hip stay within their speed limits in "
    "support with the trunk upright. Amber: it plans, but those joint speeds exceed their limits. Red: infeasible. "
    "The trunk's turn in flight, the torques and the true dynamics are checked by the full design only.*"
)
