"""Validation of synth's outputs against their JSON Schemas (synth/schemas/), for the tests."""

from __future__ import annotations

import json
from functools import cache
from typing import Any

import jsonschema
from referencing import Registry, Resource

from synth.io.serialize import schema_names, schema_path


@cache
def registry() -> Registry:
    """Every schema, by file name, so that ``defs.schema.json#/$defs/...`` resolves."""
    resources = []
    for name in [*schema_names(), "defs"]:
        doc = json.loads(schema_path(name).read_text(encoding="utf-8"))
        resources.append((f"{name}.schema.json", Resource.from_contents(doc)))
    return Registry().with_resources(resources)


@cache
def validator(name: str) -> jsonschema.Draft202012Validator:
    """The validator of output ``name``."""
    doc = json.loads(schema_path(name).read_text(encoding="utf-8"))
    return jsonschema.Draft202012Validator(doc, registry=registry())


def validate(name: str, doc: Any) -> None:
    """Raise with every violation of schema ``name`` by ``doc`` listed (path and message)."""
    errors = sorted(validator(name).iter_errors(doc), key=lambda e: list(e.absolute_path))
    if errors:
        lines = []
        for e in errors[:20]:
            deepest = jsonschema.exceptions.best_match([e, *(e.context or [])])
            where = "/".join(str(p) for p in deepest.absolute_path) or "<root>"
            lines.append(f"  {where}: {deepest.message[:300]}")
        raise AssertionError(f"{len(errors)} violation(s) of {name}.schema.json:\n" + "\n".join(lines))
