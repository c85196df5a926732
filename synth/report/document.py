"""The report's document model: blocks (headings, paragraphs, tables of cells, figures) that the HTML and Markdown
renderings (:mod:`synth.report.html`, :mod:`synth.report.markdown`) both draw from, so that they say the same."""

from __future__ import annotations

from dataclasses import dataclass, field

TITLE = "synth: closed-form vs qp vs paper-literal (the printed paper)"


@dataclass
class Cell:
    """A table cell: its text, a style class (``ok``, ``bad``, ``err``, ``num``, ``vec``), an
    optional tooltip, and an optional key/value written as ``data-key``/``data-value`` in HTML."""

    text: str
    cls: str = ""
    title: str = ""
    key: str = ""
    value: float | None = None
    colspan: int = 1
    link: str = ""


@dataclass
class Table:
    """A table: ``columns`` are the (flat) column names; ``groups`` optionally a first header row of
    ``(label, span)`` pairs (HTML only; Markdown prefixes the group label to each column)."""

    columns: list[str]
    rows: list[list[Cell]]
    groups: list[tuple[str, int]] | None = None
    id: str = ""
    cls: str = ""
    row_keys: list[str] = field(default_factory=list)


@dataclass
class Heading:
    """A section heading with an anchor."""

    level: int
    text: str
    anchor: str = ""


@dataclass
class Para:
    """A paragraph; ``cls`` ``note``, ``error`` or ``""``."""

    text: str
    cls: str = ""


@dataclass
class Bullets:
    """A bullet list."""

    items: list[str]
    cls: str = ""


@dataclass
class Pre:
    """Preformatted text (tracebacks, messages)."""

    text: str
    cls: str = ""


@dataclass
class Figure:
    """A PNG picture with a caption; ``file`` is its path relative to the report directory."""

    png: bytes
    file: str
    caption: str


@dataclass
class Figures:
    """Pictures side by side."""

    items: list[Figure]


@dataclass
class Side:
    """Blocks side by side (HTML; one after the other in Markdown)."""

    items: list[Heading | Para | Bullets | Pre | Table | Figures]


Block = Heading | Para | Bullets | Pre | Table | Figures | Side
