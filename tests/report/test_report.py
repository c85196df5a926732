"""`synth compare`: the HTML report is self-contained and agrees with the library; the Markdown twin
references existing pictures; problems with errors are reported, not fatal.

The report is built once (in-process, one worker) over two fast problem files, a file that does
not load, a problem whose commands are ill-posed (start at the goal) and one whose QP is
infeasible (an uncertainty set too large).
"""

from __future__ import annotations

import base64
import io
import math
import re
import subprocess
import sys
import tomllib
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from synth import closed_form_command, load_problem, synthesize
from synth.analysis.simulation import simulate
from synth.certify.margins import margins_from_state
from synth.geometry.state import contact_state
from synth.report.run import build_report

ROOT = Path(__file__).resolve().parents[2]
TIPPING = ROOT / "problems" / "box-tipping-over-table-edge.toml"
CHAMFER = ROOT / "problems" / "peg-at-chamfer.toml"
BAD = ROOT / "tests" / "bad_problems" / "mu-negative.toml"


# --------------------------------------------------------------------------------------------
# A tiny HTML model: elements with attributes, text and children
# --------------------------------------------------------------------------------------------


class Node:
    """An element: tag, attributes, own text parts and children."""

    def __init__(self, tag: str, attrs: dict[str, str | None], parent: Node | None) -> None:
        self.tag, self.attrs, self.parent = tag, attrs, parent
        self.children: list[Node] = []
        self.parts: list[str] = []

    @property
    def text(self) -> str:
        """All text inside, in document order (own text first: enough for table cells)."""
        return "".join(self.parts) + "".join(c.text for c in self.children)

    def find_all(self, tag: str | None = None, **attrs: str) -> list[Node]:
        """Descendants with ``tag`` and attribute values (``data_key=`` means ``data-key``)."""
        out = []
        for c in self.children:
            if (tag is None or c.tag == tag) and all(c.attrs.get(k.replace("_", "-")) == v for k, v in attrs.items()):
                out.append(c)
            out += c.find_all(tag, **attrs)
        return out


VOID = {"meta", "img", "br", "hr", "link", "input"}


class TreeBuilder(HTMLParser):
    """Builds a :class:`Node` tree (void elements have no children)."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.root = Node("#root", {}, None)
        self.cur = self.root

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:  # noqa: D102
        node = Node(tag, dict(attrs), self.cur)
        self.cur.children.append(node)
        if tag not in VOID:
            self.cur = node

    def handle_endtag(self, tag: str) -> None:  # noqa: D102
        n: Node | None = self.cur
        while n is not None and n.tag != tag:
            n = n.parent
        if n is not None and n.parent is not None:
            self.cur = n.parent

    def handle_data(self, data: str) -> None:  # noqa: D102
        self.cur.parts.append(data)


def parse(html: str) -> Node:
    b = TreeBuilder()
    b.feed(html)
    b.close()
    return b.root


def first_number(text: str) -> float:
    m = re.search(r"[-+]?\d+(\.\d+)?(e[-+]?\d+)?", text.replace("\u2212", "-"))
    assert m, text
    return float(m.group(0))


# --------------------------------------------------------------------------------------------
# The report, built once
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("compare")
    with open(ROOT / "problems" / "box-on-table.toml", "rb") as fh:
        data = tomllib.load(fh)
    at_goal = (ROOT / "problems" / "box-on-table.toml").read_text().replace("x = 1.0\ny = 0.25", "x = 0.0\ny = 0.25")
    assert at_goal != (ROOT / "problems" / "box-on-table.toml").read_text() and data["goal"]["x"] == 1.0
    illposed = tmp / "box-at-goal.toml"
    illposed.write_text(at_goal.replace('name = "box-on-table"', 'name = "box-at-goal"'))
    huge = CHAMFER.read_text().replace("mu = [0.2, 0.4]\nnormal_angle = 0.03", "mu = [0.05, 0.9]\nnormal_angle = 0.3")
    assert huge != CHAMFER.read_text()
    infeasible = tmp / "chamfer-huge-uncertainty.toml"
    infeasible.write_text(huge.replace('name = "peg-at-chamfer"', 'name = "chamfer-huge-uncertainty"'))
    paths = [str(TIPPING), str(CHAMFER), str(BAD), str(illposed), str(infeasible)]
    out = tmp / "report"
    report = build_report(paths, out, jobs=1, progress=False)
    html = (out / "index.html").read_text(encoding="utf-8")
    return {"out": out, "report": report, "html": html, "tree": parse(html), "paths": paths,
            "md": (out / "report.md").read_text(encoding="utf-8")}


def summary_row(tree: Node, slug: str) -> Node:
    (table,) = tree.find_all("table", id="summary")
    rows = [r for r in table.find_all("tr") if r.attrs.get("data-problem") == slug]
    assert len(rows) == 1, slug
    return rows[0]


def cell(row: Node, key: str) -> Node:
    cells = row.find_all("td", data_key=key)
    assert len(cells) == 1, key
    return cells[0]


def slug_of(built, path: Path | str) -> str:
    (p,) = [p for p in built["report"].problems if p.path == str(path)]
    return p.slug


def section(tree: Node, slug: str, html: str) -> str:
    """The HTML of a problem's section: from its heading to the next h2."""
    start = html.index(f'<h2 id="{slug}">')
    nxt = html.find("<h2 ", start + 1)
    return html[start:nxt if nxt > 0 else len(html)]


# --------------------------------------------------------------------------------------------
# Tests
# --------------------------------------------------------------------------------------------


@pytest.mark.slow
def test_the_report_files_are_written(built):
    """index.html, report.md, report.json and the pictures are written; one problem section each."""
    out = built["out"]
    for name in ("index.html", "report.md", "report.json"):
        assert (out / name).stat().st_size > 0
    pngs = list((out / "img").glob("*.png"))
    # situation + two closed-loop pictures for each problem that loads and simulates
    assert len(pngs) >= 3 * 2
    tree = built["tree"]
    for p in built["report"].problems:
        assert tree.find_all("h2", id=p.slug), p.slug


@pytest.mark.slow
def test_the_html_has_no_external_references(built):
    """No http(s) URL anywhere, every src/href is a data URI or an in-page anchor, no external
    style sheets, scripts, fonts or imports."""
    html = built["html"]
    assert "http://" not in html and "https://" not in html
    assert "@import" not in html and "url(" not in html
    tree = built["tree"]
    assert not tree.find_all("link") and not tree.find_all("script") and not tree.find_all("iframe")
    for node in tree.find_all():
        for attr in ("src", "href", "srcset", "data", "poster"):
            v = node.attrs.get(attr)
            if v is None:
                continue
            assert v.startswith("data:") or v.startswith("#"), (node.tag, attr, v[:60])
            if v.startswith("#"):
                assert tree.find_all(id=v[1:]), f"dangling anchor {v}"
    assert tree.find_all("style"), "the CSS is inline"


@pytest.mark.slow
def test_every_image_is_an_embedded_valid_png(built):
    """Every <img> is a base64 PNG data URI that decodes to a valid, non-empty picture (or inline SVG)."""
    imgs = built["tree"].find_all("img")
    assert len(imgs) >= 6
    for img in imgs:
        src = img.attrs["src"] or ""
        assert src.startswith("data:image/png;base64,"), src[:40]
        data = base64.b64decode(src.split(",", 1)[1], validate=True)
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        with Image.open(io.BytesIO(data)) as im:
            im.load()  # decodes every pixel (fails on truncated or corrupt data)
            assert im.format == "PNG" and im.width >= 200 and im.height >= 150
            lo, hi = im.convert("L").getextrema()
            assert hi - lo > 50, "not a blank picture"


@pytest.mark.slow
def test_the_summary_lists_every_problem_in_order(built):
    """One summary row per input file, in input order, linking to its section."""
    (table,) = built["tree"].find_all("table", id="summary")
    slugs = [r.attrs["data-problem"] for r in table.find_all("tr") if "data-problem" in r.attrs]
    report = built["report"]
    assert slugs == [p.slug for p in report.problems]
    assert [p.path for p in report.problems] == built["paths"]
    for p in report.problems:
        row = summary_row(built["tree"], p.slug)
        a = cell(row, "problem").find_all("a")[0]
        assert a.attrs["href"] == f"#{p.slug}" and a.text == p.name


@pytest.mark.slow
def test_the_numbers_agree_with_the_library(built):
    """The QP - closed form difference, the paper-literal difference, the forward status, the margins
    and the closed-loop final error shown for peg-at-chamfer are the library's."""
    pr = load_problem(CHAMFER)
    cf, qp = closed_form_command(pr), synthesize(pr)
    lit = closed_form_command(pr, paper_literal=True)
    d = float(np.linalg.norm(qp.v_c - cf.v_c))
    assert d > 1e-3  # a robust QP: the difference is real
    row = summary_row(built["tree"], slug_of(built, CHAMFER))
    c = cell(row, "dvc_abs")
    assert float(c.attrs["data-value"]) == pytest.approx(d, rel=1e-9)
    assert first_number(c.text) == pytest.approx(d, rel=2e-3)  # shown with 3 significant digits
    rel = cell(row, "dvc_rel")
    assert float(rel.attrs["data-value"]) == pytest.approx(d / np.linalg.norm(cf.v_c), rel=1e-9)
    dl = float(np.linalg.norm(lit.v_c - cf.v_c))
    assert first_number(cell(row, "literal_dvc").text) == pytest.approx(dl, rel=2e-3)
    dev = max(float(np.linalg.norm(s.v_o - cf.v_t)) for s in lit.predicted.solutions)
    assert float(cell(row, "literal_dev").attrs["data-value"]) == pytest.approx(dev, rel=1e-9)
    assert cell(row, "forward_qp").text.startswith(qp.predicted.status)
    st = contact_state(pr)
    for key, cmd in (("fn_cf", cf), ("fn_qp", qp)):
        m = margins_from_state(st, cmd.v_c, cmd.desired_modes, size=pr.size)
        assert first_number(cell(row, key).text) == pytest.approx(m.min_normal_force, rel=2e-3)
        assert float(cell(row, key).attrs["data-value"]) == pytest.approx(m.min_normal_force, rel=1e-9)
    res = simulate(pr, "qp", uncertainty=pr.uncertainty)  # the report's closed loop uses the robust QP too
    sim = cell(row, "sim_qp")
    assert ("\u2713" in sim.text) == res.reached_goal
    assert float(sim.attrs["data-value"]) == pytest.approx(res.final_error, rel=1e-6, abs=1e-12)
    # the section shows the same difference, and the command vectors
    sec = section(built["tree"], slug_of(built, CHAMFER), built["html"])
    assert f"{d:.4g}" in sec.replace("\u2212", "-")
    for x in qp.v_c:
        assert f"{x:+.4g}".replace("-", "\u2212") in sec


@pytest.mark.slow
def test_the_markdown_twin_references_existing_pictures(built):
    """report.md has the summary (every problem) and one existing, valid PNG per picture of the HTML."""
    md, out = built["md"], built["out"]
    refs = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(refs) == len(built["tree"].find_all("img"))
    for ref in refs:
        assert ref.startswith("img/") and not re.match(r"[a-z]+://", ref)
        f = out / ref
        assert f.is_file(), ref
        with Image.open(f) as im:
            im.verify()
    head = md.split("## Observations")[0]
    for p in built["report"].problems:
        assert f"[{p.name}](#{p.slug})" in head
        assert f'<a id="{p.slug}"></a>' in md
    assert "http://" not in md and "https://" not in md


@pytest.mark.slow
def test_problems_with_errors_are_shown_as_errors(built):
    """A file that does not load is an error row and section; ill-posed and infeasible commands are
    shown in their problem's row and section, next to what did work."""
    tree, html = built["tree"], built["html"]
    slug = slug_of(built, BAD)
    row = summary_row(tree, slug)
    err = cell(row, "error")
    assert "err" in (err.attrs.get("class") or "") and "ProblemFileError" in err.text and "mu" in err.text
    assert "could not be loaded" in section(tree, slug, html)

    at_goal = [p for p in built["report"].problems if p.name == "box-at-goal"][0]
    row = summary_row(tree, at_goal.slug)
    assert "IllPosedError" in cell(row, "forward_cf").text and "IllPosedError" in cell(row, "forward_qp").text
    sec = section(tree, at_goal.slug, html)
    assert sec.count("IllPosedError") >= 3 and "already at the goal" in sec  # closed form, QP, paper-literal

    huge = [p for p in built["report"].problems if p.name == "chamfer-huge-uncertainty"][0]
    row = summary_row(tree, huge.slug)
    assert "InfeasibleError" in cell(row, "forward_qp").text
    assert cell(row, "forward_cf").text.startswith("unique")  # the closed form is still computed
    assert "InfeasibleError" in section(tree, huge.slug, html)
    assert built["report"].n_failed == 1  # only the file that does not load


@pytest.mark.slow
def test_progress_lines_and_exit_code_of_the_cli(tmp_path):
    """`python -m synth compare` (two workers) prints one progress line per problem and exits 1 when a
    file does not load; the report is still written."""
    out = tmp_path / "rep"
    corner = ROOT / "problems" / "corner-on-table-tilted.toml"
    p = subprocess.run([sys.executable, "-m", "synth", "compare", str(corner), str(BAD), "--out", str(out),
                        "--jobs", "2"], capture_output=True, text=True, cwd=tmp_path)
    assert "Traceback" not in p.stderr, p.stderr
    assert p.returncode == 1
    lines = [ln for ln in p.stderr.splitlines() if re.match(r"\[\d+/2\] ", ln)]
    assert len(lines) == 2 and any("ProblemFileError" in ln for ln in lines)
    assert (out / "index.html").is_file() and (out / "report.md").is_file()
    assert "wrote" in p.stdout


def test_relative_difference_is_nan_safe():
    """Formatting helpers: nan is '-', -0 is '0', percentages."""
    from synth.report.format import num, pct

    assert num(math.nan) == "-" and num(-0.0) == "0" and num(math.inf) == "inf"
    assert pct(0.25) == "25\u00a0%" and pct(math.nan) == "-"


@pytest.mark.slow
def test_drawing_leaves_the_session_backend_and_pyplot_alone():
    """plot.py draws on bare Figures: the user's backend is not switched and no pyplot figure is left open."""
    code = ("import matplotlib; matplotlib.use('svg'); import matplotlib.pyplot as plt\n"
            "import synth, synth.report.plot as p\n"
            "pr = synth.load_problem('problems/box-on-table.toml')\n"
            "fig = p.draw_contact_situation(pr)\n"
            "assert fig.axes and matplotlib.get_backend() == 'svg', matplotlib.get_backend()\n"
            "assert plt.get_fignums() == [], plt.get_fignums()\n"
            "p.figure_png(fig)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr
