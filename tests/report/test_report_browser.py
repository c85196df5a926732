"""The comparison report in a real browser: headless Chromium loads every embedded picture, offline,
renders a non-blank page, and shows no success mark for an outcome that is not unique; every picture of the
report has a legend (checked on the matplotlib figure objects the report drew).

Needs ``/usr/bin/chromium`` (Debian package ``chromium``); skipped without it, except when the
environment variable ``CI`` is set (then missing Chromium is a failure).
"""

from __future__ import annotations

import html as html_lib
import os
import re
import subprocess
from pathlib import Path
from typing import Any

import pytest
from PIL import Image

from synth.report.run import build_report

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = Path("/usr/bin/chromium")
#: peg-in-hole-wedging-mu1: the closed form's outcome there is ambiguous (two solutions of the forward model).
PROBLEMS = [ROOT / "problems" / "corner-on-table-tilted.toml", ROOT / "problems" / "peg-in-hole-wedging-mu1.toml",
            ROOT / "tests" / "bad_problems" / "mu-negative.toml"]
#: A contact label, e.g. "B v0|f0.e2" (synth.model.problem.ContactSpec.label).
LABEL = re.compile(r"\b[AB] [ve]\d+\|f\d+\.[ve]\d+")
#: A forward-model outcome cell that is not unique (synth.forward statuses "ambiguous" with the number of solutions,
#: or "none" with its mark).
NOT_UNIQUE = re.compile(r"^(ambiguous \(\d+\)|none [\u2713\u2717])")

#: Written into a copy of the page: on window load, how many <img> decoded, out of how many.
CHECK_SCRIPT = """<script>
window.addEventListener("load", function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  var el = document.createElement("div");
  el.id = "img-check";
  el.setAttribute("data-loaded", String(ok));
  el.setAttribute("data-total", String(imgs.length));
  el.textContent = "images loaded " + ok + "/" + imgs.length;
  document.body.appendChild(el);
});
</script>
"""


@pytest.fixture(scope="module")
def chromium() -> Path:
    if not (CHROMIUM.is_file() and os.access(CHROMIUM, os.X_OK)):
        msg = f"{CHROMIUM} not found: install the Debian package chromium (apt-get install -y chromium)"
        if os.environ.get("CI"):
            pytest.fail(f"CI is set and {msg}")
        pytest.skip(msg)
    return CHROMIUM


#: The matplotlib figures the report turned into pictures, by the order it drew them (filled by ``report_dir``).
FIGURES: list[Any] = []


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory) -> Path:
    """The report of PROBLEMS, built in this process (jobs=1) with every figure it draws kept in FIGURES."""
    from synth.report import plot

    out = tmp_path_factory.mktemp("browser") / "report"
    real = plot.figure_png

    def keep(fig: Any, **kw: Any) -> bytes:
        FIGURES.append(fig)
        return real(fig, **kw)

    FIGURES.clear()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(plot, "figure_png", keep)
        build_report([str(p) for p in PROBLEMS], out, jobs=1, progress=False)
    return out


def run_chromium(binary: Path, tmp: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """Headless Chromium with no network (every host name fails to resolve) and a fresh profile."""
    cmd = [str(binary), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--disable-extensions", "--disable-dev-shm-usage", "--host-resolver-rules=MAP * ~NOTFOUND",
           f"--user-data-dir={tmp / 'profile'}", *args]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=180, cwd=tmp)
    assert p.returncode == 0, f"chromium exited {p.returncode}:\n{p.stderr[-3000:]}"
    return p


@pytest.mark.slow
def test_every_image_loads_in_chromium(chromium, report_dir, tmp_path):
    """In a copy of the page with a tiny load-time script, every <img> is complete with a natural width."""
    html = (report_dir / "index.html").read_text(encoding="utf-8")
    n_img = len(re.findall(r"<img\b", html))
    assert n_img >= 3
    page = tmp_path / "check.html"
    page.write_text(html.replace("</body>", CHECK_SCRIPT + "</body>"), encoding="utf-8")
    p = run_chromium(chromium, tmp_path, "--virtual-time-budget=10000", "--dump-dom", page.as_uri())
    m = re.search(r'<div id="img-check" data-loaded="(\d+)" data-total="(\d+)">', p.stdout)
    assert m, "the check script did not run; DOM tail:\n" + p.stdout[-2000:]
    loaded, total = int(m.group(1)), int(m.group(2))
    assert total == n_img and loaded == total, f"{loaded} of {total} images loaded"
    assert "ProblemFileError" in p.stdout  # the error row is rendered too


@pytest.mark.slow
def test_screenshot_is_a_non_blank_page(chromium, report_dir, tmp_path):
    """A 1280x2000 screenshot of the report is a valid PNG with text, tables and pictures on it."""
    shot = tmp_path / "screenshot.png"
    run_chromium(chromium, tmp_path, "--window-size=1280,2000", "--hide-scrollbars", "--virtual-time-budget=10000",
                 f"--screenshot={shot}", (report_dir / "index.html").as_uri())
    assert shot.is_file() and shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with Image.open(shot) as im:
        im.load()
        assert im.size == (1280, 2000)
        gray = im.convert("L")
        lo, hi = gray.getextrema()
        assert hi - lo > 150, "blank screenshot"
        hist = gray.histogram()
        dark = sum(hist[:128]) / (im.width * im.height)
        assert dark > 0.005, f"almost nothing drawn ({dark:.2%} dark pixels)"
        colors = im.convert("RGB").getcolors(maxcolors=1 << 20)
        assert colors is not None and len(colors) > 200, "no pictures (too few colors)"
    keep = os.environ.get("SYNTH_KEEP_SCREENSHOT")
    if keep:
        Path(keep).write_bytes(shot.read_bytes())


def _cells(dom: str) -> list[str]:
    """The text of every table cell of a rendered page."""
    return [html_lib.unescape(re.sub(r"<[^>]+>", "", c)).strip()
            for c in re.findall(r"<td\b[^>]*>(.*?)</td>", dom, flags=re.S)]


@pytest.mark.slow
def test_no_success_mark_next_to_an_outcome_that_is_not_unique(chromium, report_dir, tmp_path):
    """In the page Chromium renders, no cell that shows an ambiguous (or empty) outcome carries the check mark, and
    such a cell is there (the wedged peg's closed form is ambiguous), marked with the cross."""
    dom = run_chromium(chromium, tmp_path, "--virtual-time-budget=10000", "--dump-dom",
                       (report_dir / "index.html").as_uri()).stdout
    cells = _cells(dom)
    assert cells, "no table cells rendered"
    outcome = [c for c in cells if NOT_UNIQUE.match(c)]
    assert any(c.startswith("ambiguous") for c in outcome), "the ambiguous outcome is not in the page"
    marked = [c for c in outcome if "\u2713" in c]
    assert not marked, f"success mark next to a non-unique outcome: {marked}"
    assert all("\u2717" in c for c in outcome), outcome
    assert any("\u2713" in c for c in cells), "no success mark at all: the check could not fail"


@pytest.mark.slow
def test_every_picture_of_the_report_has_a_legend(report_dir):
    """Every figure the report drew has a legend with entries on each of its axes, axis labels with units and a
    caption (which explains the contact labels when the legend names contacts), and there is one figure per picture
    of the page (axes sharing a time axis label it once)."""
    from synth.report.plot import LABEL_NOTE, caption_of

    page = (report_dir / "index.html").read_text(encoding="utf-8")
    n_img = len(re.findall(r"<img\b", page))
    assert FIGURES and len(FIGURES) == n_img
    labelled = 0
    for i, fig in enumerate(FIGURES):
        axes = [ax for ax in fig.axes if ax.get_visible() and ax.name != "colorbar"]
        assert axes, f"figure {i}: no axes"
        for ax in axes:
            legend = ax.get_legend()
            assert legend is not None, f"figure {i}, axes {ax.get_title()!r}: no legend"
            assert [t.get_text() for t in legend.get_texts() if t.get_text()], f"figure {i}: an empty legend"
            assert ax.get_ylabel(), f"figure {i}, axes {ax.get_title()!r}: no y label"
        for xl in {ax.get_xlabel() for ax in axes} - {""} or {""}:
            assert re.search(r"\[[^]]+\]", xl), f"figure {i}: x axis {xl!r} without a unit"
        assert caption_of(fig), f"figure {i}: no caption"
        texts = " ".join(t.get_text() for ax in axes for t in ax.get_legend().get_texts())
        if LABEL.search(texts):  # a contact label in the legend: the caption says how to read it
            assert LABEL_NOTE in caption_of(fig).replace("  ", " "), f"figure {i}: contact labels not explained"
            labelled += 1
    assert labelled, "no picture names a contact: the label check could not fail"
