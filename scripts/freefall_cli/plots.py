"""PNG plots of an extension's time series: ``simulate --plot``, ``replay --plot`` and ``rig`` draw the same ones.

A series is a mapping ``"time"`` -> seconds since the release and ``"<gear_id>.<quantity>"`` -> values in SI
units, as :data:`freefall_sim.model.extension.SERIES_QUANTITIES` names them. Each gear has its own colour *and*
line style (the two main gears of a level extension coincide: the right one's dots sit on the left one's
dashes), every limit and lock line is in the legend, and the time axis covers the extension (from just before
the release to just after the last lock), not the idle time around it. :func:`plot_summary` puts the paper's
Figs 6-7 (angle, kinetic energy) and the pressures beside the verdict table, one figure per run.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from freefall_common.gears import BY_ID, GEAR_IDS

# (file stem, title, y label, [(quantity, scale to the plotted unit, panel title)]); two quantities: two panels
FIGURES = (
    ("angles", "Gear angle (paper, Fig. 6)", "angle (deg)", [("angle", 57.29577951308232, "")]),
    ("angular_velocity", "Gear angular velocity", "angular velocity (rad/s)", [("angular_velocity", 1.0, "")]),
    ("kinetic_energy", "Gear kinetic energy (paper, Fig. 7)", "kinetic energy (J)", [("kinetic_energy", 1.0, "")]),
    (
        "pressures",
        "Actuator chamber pressures",
        "pressure (bar abs)",
        [("extend_chamber_pressure", 1e-5, "extend chamber"), ("retract_chamber_pressure", 1e-5, "retract chamber")],
    ),
    (
        "flows",
        "Line flows out of the actuator",
        "flow (l/min)",
        [("extend_line_flow", 6e4, "extend line"), ("retract_line_flow", 6e4, "retract line")],
    ),
)
# One look per gear, in gear order: colour, line style, width (the later ones drawn thinner, on top).
LOOKS = (("C0", "-", 1.8), ("C1", "--", 2.4), ("C2", ":", 1.8), ("C3", "-.", 1.6))
MARGIN = 0.4  # s shown before the release and after the last lock


def look(gear_id: str) -> dict[str, Any]:
    """Matplotlib line options of a gear."""
    colour, style, width = LOOKS[GEAR_IDS.index(gear_id) % len(LOOKS)]
    return {"color": colour, "ls": style, "lw": width}


@dataclass(frozen=True)
class VerdictRow:
    """One gear's line of the summary's verdict table."""

    gear_id: str
    locked: bool
    extension_time: float | None  # s
    kinetic_energy_at_lock: float | None  # J
    limits: str  # e.g. "<= 12 s, [2, 120] J"
    passed: bool | None  # None: not judged (simulate without limits)


def limits_text(limits: Any) -> str:
    """A gear's acceptance limits (GearLimits) in words."""
    return f"<= {limits.max_extension_time:g} s, [{limits.lock_energy_min:g}, {limits.lock_energy_max:g}] J"


def time_window(time: Sequence[float], lock_times: Mapping[str, float | None] | None) -> tuple[float, float]:
    """The x range of an extension: from just before the release (t = 0) to just after the last lock (or the
    end of the data when a gear did not lock: its lock time None, or nothing locked)."""
    start = max(min(time), -MARGIN) if time else 0.0
    end = max(time) if time else 1.0
    locks = list((lock_times or {}).values())
    if locks and None not in locks:
        end = min(end, max(t for t in locks if t is not None) + MARGIN)
    return start, max(end, start + 1e-3)


def _draw(ax: Any, series: Mapping[str, Sequence[float]], quantity: str, scale: float) -> bool:
    drew = False
    for gear_id in GEAR_IDS:
        values = series.get(f"{gear_id}.{quantity}")
        if values is None:
            continue
        ax.plot(series["time"], [v * scale for v in values], label=BY_ID[gear_id].label.lower(), **look(gear_id))
        drew = True
    return drew


def _decorate(
    ax: Any,
    window: tuple[float, float],
    lock_times: Mapping[str, float | None] | None,
    limits: Mapping[str, tuple[float, float]] | None = None,
) -> None:
    for gear_id, t_lock in (lock_times or {}).items():
        if t_lock is None:
            continue  # released, not locked
        ax.axvline(
            t_lock,
            color=look(gear_id)["color"],
            lw=0.9,
            ls=(0, (1, 3)),
            label=f"{BY_ID[gear_id].label.lower()} locks, {t_lock:.2f} s",
        )
    shared: dict[tuple[float, float], list[str]] = {}
    for gear_id, band in (limits or {}).items():
        shared.setdefault(band, []).append(BY_ID[gear_id].label.lower())
    for index, (band, labels) in enumerate(shared.items()):
        for k, bound in enumerate(band):
            ax.axhline(
                bound,
                color="0.35" if index == 0 else "0.6",
                lw=0.9,
                ls=(0, (6, 2, 1, 2)),
                label=f"lock-energy limits {', '.join(labels)}: [{band[0]:g}, {band[1]:g}] J" if k == 0 else None,
            )
    ax.set_xlim(*window)
    ax.set_xlabel("time since release (s)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=7)


def plot_series(
    series: Mapping[str, Sequence[float]],
    out_dir: Path,
    *,
    energy_limits: Mapping[str, tuple[float, float]] | None = None,
    lock_times: Mapping[str, float | None] | None = None,
    title_suffix: str = "",
) -> list[Path]:
    """Draw every figure of :data:`FIGURES` into ``out_dir``; returns the files written.

    ``energy_limits`` (gear id -> (min, max) J) are drawn on the kinetic-energy plot, ``lock_times`` (s since
    the release) as lines on every plot; both are in the legends.
    """
    plt = _pyplot()
    out_dir.mkdir(parents=True, exist_ok=True)
    window = time_window(series["time"], lock_times)
    written = []
    for stem, title, ylabel, curves in FIGURES:
        if not any(f"{g}.{q}" in series for g in GEAR_IDS for q, _, _ in curves):
            continue  # e.g. a bag holds no line flows
        fig, axes = plt.subplots(len(curves), 1, figsize=(8, 3.2 + 2.2 * len(curves)), dpi=110, squeeze=False)
        for ax, (quantity, scale, panel) in zip(axes[:, 0], curves):
            _draw(ax, series, quantity, scale)
            _decorate(ax, window, lock_times, energy_limits if stem == "kinetic_energy" else None)
            ax.set_ylabel(ylabel)
            if panel:
                ax.set_title(panel, fontsize=9)
        fig.suptitle(title + title_suffix)
        fig.tight_layout()
        path = out_dir / f"{stem}.png"
        fig.savefig(path)
        plt.close(fig)
        written.append(path)
    return written


def plot_summary(
    series: Mapping[str, Sequence[float]],
    out_dir: Path,
    rows: Sequence[VerdictRow],
    *,
    verdict: str,
    energy_limits: Mapping[str, tuple[float, float]] | None = None,
    lock_times: Mapping[str, float | None] | None = None,
    title: str = "Emergency extension",
) -> Path:
    """One figure of a run: angle (Fig. 6), kinetic energy (Fig. 7) and retract-chamber pressure side by side,
    and under them the verdict table. Written to ``out_dir/summary.png``."""
    plt = _pyplot()
    out_dir.mkdir(parents=True, exist_ok=True)
    window = time_window(series["time"], lock_times)
    fig = plt.figure(figsize=(15, 7.5), dpi=100)
    grid = fig.add_gridspec(2, 3, height_ratios=[3, 1.25])
    panels = (
        ("angle", 57.29577951308232, "angle (deg)", "Gear angle (paper, Fig. 6)", None),
        ("kinetic_energy", 1.0, "kinetic energy (J)", "Kinetic energy (paper, Fig. 7)", energy_limits),
        ("retract_chamber_pressure", 1e-5, "pressure (bar abs)", "Retract-chamber pressure", None),
    )
    for column, (quantity, scale, ylabel, panel_title, limits) in enumerate(panels):
        ax = fig.add_subplot(grid[0, column])
        _draw(ax, series, quantity, scale)
        _decorate(ax, window, lock_times, limits)
        ax.set_ylabel(ylabel)
        ax.set_title(panel_title, fontsize=10)
    table_ax = fig.add_subplot(grid[1, :])
    table_ax.axis("off")
    cells = [
        [
            r.gear_id,
            "yes" if r.locked else "NO",
            "-" if r.extension_time is None else f"{r.extension_time:.3f}",
            "-" if r.kinetic_energy_at_lock is None else f"{r.kinetic_energy_at_lock:.2f}",
            r.limits,
            "-" if r.passed is None else ("ok" if r.passed else "FAIL"),
        ]
        for r in rows
    ]
    table = table_ax.table(
        cellText=cells,
        colLabels=["gear", "locked", "extension time (s)", "lock energy (J)", "limits", "verdict"],
        loc="center",
        cellLoc="center",
    )
    table.scale(1, 1.5)
    for (row, _), cell in table.get_celld().items():
        if row > 0 and rows[row - 1].passed is False:
            cell.set_facecolor("#f6d5d2")
    fig.suptitle(f"{title}: {verdict}", fontsize=13, color="darkgreen" if verdict.startswith("PASS") else "darkred")
    fig.tight_layout()
    path = out_dir / "summary.png"
    fig.savefig(path)
    plt.close(fig)
    return path


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
