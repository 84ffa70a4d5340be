"""The pictures: each gear told apart by colour and line style, limit and lock lines in the legend, the time axis
on the extension, and one summary figure with the verdict table (checked on the figures themselves)."""

import pytest
from matplotlib.figure import Figure

from freefall_cli.plots import VerdictRow, plot_series, plot_summary, time_window
from freefall_common.gears import GEAR_IDS
from freefall_sim.model import load_nominal, run_extension

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def run():
    params = load_nominal()
    result = run_extension(params, params.nominal_flight(), sample_interval=0.02)
    locks = {g: r.extension_time for g, r in result.gears.items()}
    return result, locks


@pytest.fixture
def figures(monkeypatch):
    """Every figure the plot functions save, kept for inspection."""
    kept: list[Figure] = []
    original = Figure.savefig

    def keep(self, *args, **kwargs):
        kept.append(self)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    return kept


def test_each_gear_has_its_own_colour_and_line_style_and_every_line_is_in_the_legend(run, figures, tmp_path):
    result, locks = run
    limits = {g: (2.0, 120.0 if g == "nose_gear" else 60.0) for g in GEAR_IDS}
    written = plot_series(result.series, tmp_path, lock_times=locks, energy_limits=limits)
    assert [p.name for p in written] == [
        f"{s}.png" for s in ("angles", "angular_velocity", "kinetic_energy", "pressures", "flows")
    ]
    energy = next(f for f, p in zip(figures, written) if p.stem == "kinetic_energy").axes[0]
    curves = [line for line in energy.get_lines() if line.get_label() in ("nose", "left", "right")]
    assert len({(line.get_color(), line.get_linestyle()) for line in curves}) == 3
    assert len({line.get_linestyle() for line in curves}) == 3  # apart in grey print too
    labels = [t.get_text() for t in energy.get_legend().get_texts()]
    assert sum("locks" in label for label in labels) == 3
    assert any("lock-energy limits nose: [2, 120] J" in label for label in labels)
    assert any("lock-energy limits left, right: [2, 60] J" in label for label in labels)
    # pressures: one panel per chamber, each with every gear
    pressures = next(f for f, p in zip(figures, written) if p.stem == "pressures")
    assert [a.get_title() for a in pressures.axes] == ["extend chamber", "retract chamber"]


def test_the_time_axis_covers_the_extension_not_the_idle_time_around_it(run, figures, tmp_path):
    result, locks = run
    # as a recording: 20 s of idle time before the release and 20 s after the last lock
    before = [-20.0 + k * 0.02 for k in range(1000)]
    after = [result.series["time"][-1] + 0.02 * (k + 1) for k in range(1000)]
    series = {"time": before + list(result.series["time"]) + after}
    for key, values in result.series.items():
        if key != "time":
            series[key] = [values[0]] * 1000 + list(values) + [values[-1]] * 1000
    plot_series(series, tmp_path, lock_times=locks)
    low, high = figures[0].axes[0].get_xlim()
    assert low == pytest.approx(-0.4) and high == pytest.approx(max(locks.values()) + 0.4)
    assert time_window([0.0, 5.0], {}) == (0.0, 5.0)  # nothing locked: the data's end
    assert time_window([0.0, 5.0], {"nose_gear": 3.0, "left_main_gear": None}) == (0.0, 5.0)  # one did not lock
    assert time_window([0.0, 5.0], {"nose_gear": 3.0}) == (0.0, 3.4)


def test_summary_has_the_papers_figures_and_the_verdict_table(run, figures, tmp_path):
    result, locks = run
    rows = [
        VerdictRow(g, True, r.extension_time, r.kinetic_energy_at_lock, "<= 12 s, [2, 120] J", g != "right_main_gear")
        for g, r in result.gears.items()
    ]
    path = plot_summary(result.series, tmp_path, rows, verdict="FAIL", lock_times=locks)
    assert path == tmp_path / "summary.png" and path.read_bytes()[:4] == b"\x89PNG"
    figure = figures[-1]
    titles = [a.get_title() for a in figure.axes]
    assert "Gear angle (paper, Fig. 6)" in titles and "Kinetic energy (paper, Fig. 7)" in titles
    table = next(child for a in figure.axes for child in a.get_children() if type(child).__name__ == "Table")
    cells = table.get_celld()
    texts = {cells[key].get_text().get_text() for key in cells}
    assert {"nose_gear", "right_main_gear", "FAIL", "ok", f"{result.gears['nose_gear'].extension_time:.3f}"} <= texts
    assert "FAIL" in figure._suptitle.get_text()
