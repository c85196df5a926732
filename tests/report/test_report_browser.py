"""The comparison report in a real browser: headless Chromium loads every embedded picture, offline,
and renders a non-blank page.

Needs ``/usr/bin/chromium`` (Debian package ``chromium``); skipped without it, except when the
environment variable ``CI`` is set (then missing Chromium is a failure).
"""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest
from PIL import Image

from synth.report.run import build_report

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = Path("/usr/bin/chromium")
PROBLEMS = [ROOT / "problems" / "corner-on-table-tilted.toml", ROOT / "tests" / "bad_problems" / "mu-negative.toml"]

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


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("browser") / "report"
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
