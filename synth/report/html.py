"""HTML rendering of the comparison report (:mod:`synth.report.content`): one self-contained page.

Pictures are embedded as base64 PNG data URIs and the style sheet is inline; the page references
nothing outside itself (the only links are ``#anchors``), so it reads offline and can be mailed.
"""

from __future__ import annotations

import base64
import html
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from synth.report.document import Block, Cell, Table

CSS = """
:root { --ok: #1a7f37; --bad: #b35900; --err: #c62828; --muted: #555; --line: #d0d7de; --head: #f3f5f7; }
* { box-sizing: border-box; }
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif; margin: 0 auto;
       max-width: 1500px; padding: 1rem 1.5rem 3rem; color: #1f2328; line-height: 1.4; font-size: 14px; }
h1 { font-size: 1.6rem; margin: .4rem 0 .6rem; }
h2 { font-size: 1.3rem; margin: 2.2rem 0 .6rem; padding-top: .6rem; border-top: 2px solid var(--line); }
h3 { font-size: 1.05rem; margin: 1.4rem 0 .4rem; }
p.lead { color: var(--muted); max-width: 75em; }
p.note, ul.note { color: var(--muted); font-size: .92em; }
p.error, pre.error { color: var(--err); }
pre { background: #fbf3f3; border: 1px solid #f0c8c8; padding: .5rem .7rem; overflow-x: auto; font-size: 12px;
      white-space: pre-wrap; }
.scroll { overflow-x: auto; }
table { border-collapse: collapse; margin: .4rem 0 .6rem; font-size: 13px; }
.side { display: flex; flex-wrap: wrap; gap: 1.2rem; align-items: flex-start; }
th, td { border: 1px solid var(--line); padding: .25rem .45rem; vertical-align: top; text-align: left; }
th { background: var(--head); font-weight: 600; }
table.summary { font-size: 12px; }
table.summary th { text-align: center; padding: .2rem .25rem; }
table.summary thead tr:last-child th { white-space: nowrap; }
table.summary td { white-space: nowrap; padding: .2rem .25rem; }
table.summary td.num { font-size: 11px; letter-spacing: -.02em; }
table.summary td.wrap { white-space: normal; min-width: 4.5em; }
table.summary td.name { min-width: 10em; max-width: 12em; }
table.summary tr:nth-child(even) td { background: #fafbfc; }
table.kv td:first-child { color: var(--muted); white-space: nowrap; }
table.kv thead { display: none; }
td.num, td.vec { font-variant-numeric: tabular-nums; font-family: ui-monospace, "DejaVu Sans Mono", monospace;
                 font-size: 12px; white-space: nowrap; }
td.ok { color: var(--ok); }
td.bad { color: var(--bad); }
td.err { color: var(--err); font-weight: 600; white-space: normal !important; }
td.zero { background: #fde2e1; color: #8a1c1c; font-weight: 600; }
td.name a { font-weight: 600; color: #0b4f9c; text-decoration: none; }
.figs { display: flex; flex-wrap: wrap; gap: 1rem; align-items: flex-start; }
figure { margin: .3rem 0; flex: 0 1 580px; max-width: 100%; }
figure img { width: 100%; max-width: 660px; height: auto; border: 1px solid var(--line); }
figcaption { font-size: .85em; color: var(--muted); max-width: 560px; }
nav.toc { font-size: .92em; }
nav.toc a { margin-right: .8rem; color: #0b4f9c; text-decoration: none; display: inline-block; }
"""


def _e(text: str) -> str:
    return html.escape(text, quote=True)


def data_uri(png: bytes) -> str:
    """A PNG as a ``data:image/png;base64,...`` URI."""
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _cell(c: Cell) -> str:
    attrs = []
    if c.cls:
        attrs.append(f'class="{_e(c.cls)}"')
    if c.title:
        attrs.append(f'title="{_e(c.title)}"')
    if c.key:
        attrs.append(f'data-key="{_e(c.key)}"')
    if c.value is not None:
        attrs.append(f'data-value="{c.value!r}"')
    if c.colspan > 1:
        attrs.append(f'colspan="{c.colspan}"')
    body = _e(c.text)
    if c.link:
        body = f'<a href="{_e(c.link)}">{body}</a>'
    a = (" " + " ".join(attrs)) if attrs else ""
    return f"<td{a}>{body}</td>"


def _table(t: Table) -> str:
    out = ['<div class="scroll"><table' + (f' id="{_e(t.id)}"' if t.id else "")
           + (f' class="{_e(t.cls)}"' if t.cls else "") + "><thead>"]
    if t.groups:
        out.append("<tr>" + "".join(f'<th colspan="{span}">{_e(label)}</th>' if span > 1 else f"<th>{_e(label)}</th>"
                                    for label, span in t.groups) + "</tr>")
    out.append("<tr>" + "".join(f"<th>{_e(c)}</th>" for c in t.columns) + "</tr></thead><tbody>")
    for i, row in enumerate(t.rows):
        key = f' data-problem="{_e(t.row_keys[i])}"' if i < len(t.row_keys) else ""
        out.append(f"<tr{key}>" + "".join(_cell(c) for c in row) + "</tr>")
    out.append("</tbody></table></div>")
    return "\n".join(out)


def _block(b: Block) -> str:
    from synth.report.document import Bullets, Figures, Heading, Para, Pre, Side, Table

    if isinstance(b, Heading):
        return f'<h{b.level} id="{_e(b.anchor)}">{_e(b.text)}</h{b.level}>'
    if isinstance(b, Para):
        return f'<p class="{_e(b.cls)}">{_e(b.text)}</p>' if b.cls else f"<p>{_e(b.text)}</p>"
    if isinstance(b, Bullets):
        cls = f' class="{_e(b.cls)}"' if b.cls else ""
        return f"<ul{cls}>" + "".join(f"<li>{_e(i)}</li>" for i in b.items) + "</ul>"
    if isinstance(b, Pre):
        cls = f' class="{_e(b.cls)}"' if b.cls else ""
        return f"<pre{cls}>{_e(b.text)}</pre>"
    if isinstance(b, Table):
        return _table(b)
    if isinstance(b, Figures):
        return '<div class="figs">' + "".join(
            f'<figure><img src="{data_uri(f.png)}" alt="{_e(f.caption)}"><figcaption>{_e(f.caption)}'
            "</figcaption></figure>" for f in b.items) + "</div>"
    if isinstance(b, Side):
        return '<div class="side">' + "".join(f"<div>{_block(x)}</div>" for x in b.items) + "</div>"
    raise TypeError(f"unknown block {type(b).__name__}")


def render_html(blocks: list[Block], *, title: str) -> str:
    """The whole page."""
    from synth.report.document import Heading

    toc = [b for b in blocks if isinstance(b, Heading) and b.level == 2 and b.anchor != "summary"]
    body: list[str] = [f"<h1>{_e(title)}</h1>"]
    first_heading = True
    for b in blocks:
        if isinstance(b, Heading) and first_heading and toc:
            body.append('<nav class="toc">' + " ".join(f'<a href="#{_e(h.anchor)}">{_e(h.text)}</a>' for h in toc)
                        + "</nav>")
            first_heading = False
        body.append(_block(b))
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            f"<title>{_e(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n"
            + "\n".join(body) + "\n</body>\n</html>\n")


__all__ = ["data_uri", "render_html"]
