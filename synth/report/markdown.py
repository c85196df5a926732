"""The Markdown rendering of the report's document model (``report.md``, pictures in ``img/``)."""

from __future__ import annotations

from synth.report.document import Block, Bullets, Figures, Heading, Para, Pre, Side, Table


def _md_escape(text: str) -> str:
    return text.replace("\\", "\\\\").replace("|", "\\|").replace("*", "\\*").replace("<", "&lt;").replace("\n", " ")


def _md_table(t: Table) -> list[str]:
    cols = list(t.columns)
    if t.groups:
        flat: list[str] = []
        i = 0
        for label, span in t.groups:
            for name in cols[i:i + span]:
                flat.append(f"{label}: {name}" if label else name)
            i += span
        cols = flat
    lines = ["| " + " | ".join(_md_escape(c) for c in cols) + " |", "|" + "---|" * len(cols)]
    for row in t.rows:
        cells = []
        for c in row:
            text = _md_escape(c.text)
            if c.link:
                text = f"[{text}]({c.link})"
            if c.cls == "err":
                text = f"**{text}**"
            cells.append(text)
            cells += [""] * (c.colspan - 1)
        cells += [""] * (len(cols) - len(cells))
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def render_markdown(blocks: list[Block], *, title: str) -> str:
    """The Markdown twin: same content, pictures referenced as ``img/*.png``."""
    lines = [f"# {title}", ""]
    flat: list[Block] = []
    for b in blocks:
        flat += b.items if isinstance(b, Side) else [b]
    for b in flat:
        if isinstance(b, Heading):
            lines += [f'<a id="{b.anchor}"></a>', "", "#" * b.level + " " + b.text, ""]
        elif isinstance(b, Para):
            text = b.text.replace("<", "&lt;")
            lines += [f"**{text}**" if b.cls == "error" else (f"*{text}*" if b.cls == "note" else text), ""]
        elif isinstance(b, Bullets):
            lines += [f"- {item.replace('<', '&lt;')}" for item in b.items] + [""]
        elif isinstance(b, Pre):
            lines += ["```text", b.text.rstrip("\n"), "```", ""]
        elif isinstance(b, Table):
            lines += _md_table(b) + [""]
        elif isinstance(b, Figures):
            for f in b.items:
                lines += [f"![{f.caption}]({f.file})", "", f"*{f.caption}*", ""]
    return "\n".join(lines).rstrip() + "\n"
