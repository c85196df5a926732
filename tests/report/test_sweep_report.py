"""The sweep's self-contained report.html: rates, reasons, the paired table with McNemar p, the set-scale picture and
failed runs drawn, all from the sweep's own numbers."""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

import pytest

from synth.analysis.sweep import sweep
from synth.io.task_file import load_source
from synth.report.sweep import _failed_examples, plot_set_scales, write_sweep

ROOT = Path(__file__).resolve().parents[2]
SLOW = ROOT / "problems" / "corner-slow-slide-uncertain.toml"


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    res = sweep(load_source(SLOW), 10, seed=3, scales=(1.0, 2.0), workers=1)
    out = tmp_path_factory.mktemp("sweep")
    files = write_sweep(res, out)
    return res, files, Path(files["report"]).read_text()


@pytest.mark.slow
def test_the_report_holds_every_section_and_no_external_reference(written):
    """report.html has the success plot, the rates, the paired table, the set-scale picture and the failed runs, each
    picture embedded, nothing loaded from elsewhere."""
    res, files, page = written
    heads = re.findall(r"<h2[^>]*>([^<]*)", page)
    assert heads == ["Success against uncertainty", "Rates and reasons", "Paired: closed-form against qp",
                     "How much of the set the robust commands covered", "Failed runs"]
    n_failed = sum(1 for r in res.rows if not int(r["success"]))
    assert page.count('src="data:image/png;base64,') == 2 + min(3, n_failed)
    assert "http://" not in page and "https://" not in page
    assert set(files) >= {"report", "set_scale_plot", "csv", "summary"}


@pytest.mark.slow
def test_the_paired_table_shows_the_summary_counts_and_mcnemar_p(written):
    """Every row of the paired table is the summary's: the discordant counts and the exact McNemar p-value."""
    res, _, page = written
    p = res.summary()["paired"]
    section = page.split('id="paired-closed-form-qp"')[1].split("<h2")[0]
    cells = [[html.unescape(c) for c in re.findall(r"<td[^>]*>([^<]*)</td>", row)]
             for row in re.findall(r"<tr[^>]*>(.*?)</tr>", section, flags=re.S)]
    rows = {r[0]: r for r in cells if r}
    for name, t in [*p["by_scale"].items(), ("all", p)]:
        r = rows[name]
        assert [int(x) for x in r[1:6]] == [t["n"], t["both"], t["only closed-form"], t["only qp"], t["neither"]]
        assert float(r[6]) == pytest.approx(t["mcnemar_p"], rel=1e-2)


@pytest.mark.slow
def test_failed_examples_prefer_runs_only_that_method_failed(written):
    """The failed runs drawn are those where only that method failed first (the paired evidence), then the others."""
    res, _, _ = written
    ok = {(int(r["sample"]), r["method"]): int(r["success"]) for r in res.rows}
    ex = _failed_examples(res, n=10)
    only = [all(ok[(int(r["sample"]), m2)] for m2 in res.methods if m2 != m) for m, r in ex]
    assert only == sorted(only, reverse=True)
    assert all(not int(r["success"]) for _, r in ex)


@pytest.mark.slow
def test_the_set_scale_picture_counts_every_robust_step(written):
    """The set-scale bars add up to the robust steps of the rows (the QP's), and the axes say what they show."""
    res, _, _ = written
    fig = plot_set_scales(res)
    ax = fig.axes[0]
    total = sum(int(p.get_height()) for p in ax.patches)
    assert total == sum(int(r.get("robust_steps", 0)) for r in res.rows)
    assert "fraction of the uncertainty set" in ax.get_xlabel() and ax.get_legend() is not None


@pytest.mark.slow
def test_a_sweep_with_engine_rows_writes_its_report_drawing_only_rigid_runs(written, tmp_path):
    """With an engine's rows beside the rigid ones (--plant mujoco), failed engine runs are not replayed on synth's
    rigid model: the report is written and draws failed rigid runs only."""
    from dataclasses import replace

    res, _, _ = written
    engine_rows = [dict(r, method=f"{r['method']}@mujoco", plant="mujoco", success=0, reason="jammed",
                        message="stopped") for r in res.rows]
    both = replace(res, rows=res.rows + engine_rows, methods=res.methods + tuple(f"{m}@mujoco" for m in res.methods))
    ex = _failed_examples(both, n=100)
    assert ex and all("@" not in m for m, _ in ex)
    page = Path(write_sweep(both, tmp_path)["report"]).read_text()
    assert "Paired: closed-form against closed-form@mujoco" in page


@pytest.mark.slow
def test_the_page_embeds_exactly_the_pictures_written_beside_it(written):
    """The success and set-scale pictures in report.html are byte for byte the PNG files of the sweep (each figure is
    rendered once, for its file and the page)."""
    _, files, page = written
    embedded = [base64.b64decode(b) for b in re.findall(r'src="data:image/png;base64,([^"]+)"', page)]
    for key in ("success_plot", "set_scale_plot"):
        png = Path(files[key]).read_bytes()
        assert png.startswith(b"\x89PNG") and png in embedded
