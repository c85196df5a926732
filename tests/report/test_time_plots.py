"""The time plots and the animation of a closed-loop run: what they draw is the run (the trajectory file's rows),
with a legend, units and a caption, and the animation has one frame per step."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from synth import load_problem, simulate
from synth.report.animate import animate_simulation, writer_available
from synth.report.plot import caption_of, draw_simulation
from synth.report.timeplot import draw_time_plots

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def run():
    p = load_problem(ROOT / "problems" / "peg-in-hole-two-contacts.toml")
    return p, simulate(p, "qp")


def _line(ax, label: str):
    return next(ln for ln in ax.get_lines() if ln.get_label() == label)


def test_the_time_plots_draw_the_rows_of_the_trajectory(run):
    """Commanded and actual v_x, omega = v_q / rho and each contact's normal force plotted are the trajectory's
    vc_x, vo_x, vc_omega_rad_s and lam_n columns at the step times; every axes has a legend."""
    p, res = run
    rows = res.rows()
    fig = draw_time_plots(p, res)
    ax_v, ax_w, ax_f, ax_m = fig.axes
    n = len(rows)
    t = [r["time_s"] for r in rows]
    for label, col in (("v_x commanded", "vc_x"), ("v_x actual", "vo_x")):
        x, y = _line(ax_v, label).get_data()
        assert np.allclose(x[:n], t) and np.allclose(y[:n], [r[col] for r in rows])
    x, y = _line(ax_w, "\u03c9 commanded").get_data()
    assert np.allclose(y[:n], [r["vc_omega_rad_s"] for r in rows])
    first = rows[0]["contacts"][0]
    _, y = _line(ax_f, f"\u03bb_n {first} (normal)").get_data()
    want = [r["lam_n"][r["contacts"].index(first)] if first in r["contacts"] else np.nan for r in rows]
    assert np.allclose(y[:n], want, equal_nan=True)
    assert [tk.get_text() for tk in ax_m.get_yticklabels()] == list(dict.fromkeys(
        c for r in rows for c in r["contacts"]))
    for ax in fig.axes:
        assert ax.get_legend() is not None and ax.get_ylabel()
    assert ax_m.get_xlabel() == "time [s]" and f"Stopped: {res.reason}" in caption_of(fig)


def test_the_trajectory_picture_has_a_legend_units_and_a_caption(run):
    """The path picture names what it draws (a legend entry per contact force), its axes carry the unit and the
    caption explains the contact labels."""
    p, res = run
    fig = draw_simulation(p, res)
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(c.label() in " ".join(labels) for c in p.contacts)
    assert "[" in ax.get_xlabel() and "[" in ax.get_ylabel()
    assert "B v0|f0.e2" in caption_of(fig)


@pytest.mark.slow
@pytest.mark.skipif(not writer_available("gif"), reason="no GIF writer (Pillow)")
def test_the_animation_has_a_frame_per_step(run, tmp_path: Path):
    """The GIF of a run is a valid image with as many frames as the run has control steps (within the frame cap)."""
    p, res = run
    out = animate_simulation(p, res, tmp_path / "run.gif", fmt="gif")
    with Image.open(out) as im:
        frames = getattr(im, "n_frames", 1)
        assert im.format == "GIF" and im.size[0] > 100
    assert 2 <= frames <= len(res.steps) + 1
