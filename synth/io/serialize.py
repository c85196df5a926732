"""One serialization for every JSON, JSON-lines and CSV output (``docs/output-format.md``).

Generic and duck-typed, so that this layer stays below the results it writes: an object is serialized through its
``to_dict()``; numpy arrays and scalars become lists and numbers; a non-finite number becomes ``null`` (each schema
says what ``null`` means for its key: "not defined" or "none"). Every document starts with

- ``schema``: the name of its JSON Schema (``synth/schemas/<schema>.schema.json``),
- ``schema_version``: :data:`SCHEMA_VERSION`, raised when a key changes meaning or disappears,
- ``synth_version``,
- ``units``: the problem's units (``synth.model.units.Units.to_dict``; ``length``/``force`` ``null`` when unnamed).

Tables (trajectories) are written as CSV and as JSON lines with the same column names. Their first line is the
table's header document: in CSV a comment ``# synth {...}`` holding it as JSON, in JSON lines the first line. List
cells (one value per contact) are joined with ``;`` in CSV; the header names them in ``list_columns``.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

#: The version of every output's schema (``docs/output-format.md``).
SCHEMA_VERSION = 1
#: The prefix of a CSV file's header line.
CSV_HEADER_PREFIX = "# synth "
#: The separator of a list cell in CSV.
LIST_SEPARATOR = ";"


def jsonable(x: Any) -> Any:
    """``x`` as JSON-ready data: ``to_dict()`` of objects that have one, lists for arrays, tuples and sets (sorted),
    plain numbers for numpy scalars, ``None`` for a non-finite float, strings for paths."""
    if x is None or isinstance(x, (bool, str)):
        return x
    if isinstance(x, int):
        return int(x)
    if isinstance(x, float):  # numpy's float64 too: written as a plain float
        return float(x) if math.isfinite(x) else None
    if isinstance(x, Mapping):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, (set, frozenset)):
        return [jsonable(v) for v in sorted(x)]
    if isinstance(x, Path):
        return str(x)
    to_dict = getattr(x, "to_dict", None)
    if callable(to_dict):
        return jsonable(to_dict())
    tolist = getattr(x, "tolist", None)  # numpy arrays and scalars
    if callable(tolist):
        return jsonable(tolist())
    if hasattr(x, "__float__"):
        return jsonable(float(x))
    raise TypeError(f"cannot serialize {type(x).__name__} {x!r}")


def document(schema: str, body: Mapping[str, Any], *, units: Any = None) -> dict[str, Any]:
    """The output document ``schema``: the common head (module docstring), then ``body``; ``units`` an object with
    ``to_dict()`` (the problem's units) or a dict, unnamed units when None."""
    from synth._version import __version__

    head: dict[str, Any] = {"schema": schema, "schema_version": SCHEMA_VERSION, "synth_version": __version__,
                            "units": _units(units)}
    return jsonable({**head, **body})


def _units(units: Any) -> dict[str, Any]:
    if units is None:
        return {"length": None, "force": None, "time": "s", "angle": "rad"}
    d = jsonable(units)
    return dict(d)


def dumps(doc: Any, *, indent: int | None = 2) -> str:
    """``doc`` as JSON text (strict: no NaN or Infinity)."""
    return json.dumps(jsonable(doc), indent=indent, allow_nan=False)


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(float(v)) if math.isfinite(v) else ""
    if isinstance(v, (list, tuple)):
        return LIST_SEPARATOR.join(_cell(x) for x in v)
    return str(v)


def csv_text(header: Mapping[str, Any], columns: Sequence[str], rows: Iterable[Mapping[str, Any]]) -> str:
    """A table as CSV: the header line, the column names, one line per row (floats as ``repr``, so exact; lists
    joined with ``;``; ``null`` as an empty cell; booleans as ``true``/``false``)."""
    fh = io.StringIO(newline="")
    fh.write(CSV_HEADER_PREFIX + dumps(header, indent=None) + "\r\n")
    w = csv.writer(fh)
    w.writerow(list(columns))
    for r in rows:
        r = jsonable(r)
        w.writerow([_cell(r.get(c)) for c in columns])
    return fh.getvalue()


def jsonl_text(header: Mapping[str, Any], rows: Iterable[Mapping[str, Any]]) -> str:
    """A table as JSON lines: the header document, then one object per row."""
    lines = [dumps(header, indent=None)] + [dumps(r, indent=None) for r in rows]
    return "\n".join(lines) + "\n"


def schema_path(name: str) -> Path:
    """The JSON Schema file of output ``name`` (``synth/schemas/<name>.schema.json``, package data; the shared
    definitions are ``defs``)."""
    from importlib.resources import files

    p = Path(str(files("synth").joinpath("schemas", f"{name}.schema.json")))
    if not p.is_file():
        raise FileNotFoundError(f"no schema {name!r}: the outputs are {', '.join(schema_names())}")
    return p


def schema_names() -> list[str]:
    """The outputs that have a schema (``defs`` excluded)."""
    from importlib.resources import files

    d = Path(str(files("synth").joinpath("schemas")))
    return sorted(p.name.removesuffix(".schema.json") for p in d.glob("*.schema.json") if p.name != "defs.schema.json")


def load_schema(name: str) -> dict[str, Any]:
    """The JSON Schema of output ``name`` as a dict (its ``$ref`` point into ``defs.schema.json``, beside it)."""
    doc: dict[str, Any] = json.loads(schema_path(name).read_text(encoding="utf-8"))
    return doc


def _parse(text: str) -> Any:
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def read_table(path: str | Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Read a table written by :func:`csv_text` or :func:`jsonl_text` (by the suffix ``.csv`` or ``.jsonl``): its
    header document and its rows, CSV cells parsed back to numbers (empty: None) and list cells to lists."""
    p = Path(path)
    text = p.read_text(encoding="utf-8")
    if p.suffix == ".jsonl":
        lines = [json.loads(x) for x in text.splitlines() if x.strip()]
        return lines[0], lines[1:]
    first, _, rest = text.partition("\n")
    if not first.startswith(CSV_HEADER_PREFIX):
        raise ValueError(f"{path}: the first line is not a synth header ({CSV_HEADER_PREFIX}{{...}})")
    header = json.loads(first[len(CSV_HEADER_PREFIX):])
    lists = set(header.get("list_columns", []))
    reader = csv.DictReader(io.StringIO(rest, newline=""))
    rows = []
    for raw in reader:
        row: dict[str, Any] = {}
        for k, v in raw.items():
            if k in lists:
                row[k] = [] if v == "" else [_parse(x) for x in v.split(LIST_SEPARATOR)]
            else:
                row[k] = _parse(v)
        rows.append(row)
    return header, rows
