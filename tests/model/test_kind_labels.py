"""Contact labels name the kind's features as the conventions define them: type B is a mobile vertex against a
fixed edge, type A a mobile edge against a fixed vertex."""

from __future__ import annotations

import re
from typing import Any

import pytest

from synth import make_problem
from synth.model.kinds import KINDS

#: From conventions.md: the mobile feature, then the fixed one, of each kind.
FEATURES = {"B": ("vertex", "edge"), "A": ("edge", "vertex")}
LABEL = re.compile(r"^(?P<type>[AB]) (?P<mf>[ve])(?P<mi>\d+)\|f(?P<f>\d+)\.(?P<ff>[ve])(?P<fi>\d+)$")


@pytest.mark.parametrize("name", sorted(FEATURES))
def test_label_names_the_mobile_and_fixed_feature_letters_of_the_kind(name: str) -> None:
    """``label`` is ``<type> <mobile letter><index>|f<polygon>.<fixed letter><index>`` with ``v`` for a vertex and
    ``e`` for an edge, the features of the kind as the conventions define it."""
    mobile, fixed = FEATURES[name]
    m = LABEL.match(KINDS[name].label(3, 1, 2))
    assert m is not None, KINDS[name].label(3, 1, 2)
    assert (m["type"], m["mf"], m["mi"], m["f"], m["ff"], m["fi"]) == (name, mobile[0], "3", "1", fixed[0], "2")


def test_labels_of_a_problem_file_name_the_features_its_contacts_are_written_with() -> None:
    """In a problem with one contact of each kind, each contact's label carries the first letters of the
    features named by its file keys (``mobile_vertex`` / ``fixed_edge`` for B, ``mobile_edge`` / ``fixed_vertex``
    for A) and their indices; the docstring's example ``B v0|f0.e2`` among them."""
    data: dict[str, Any] = {
        "mu": 0.3,
        "mobile": {"vertices": [[-0.5, -0.25], [0.5, -0.25], [0.5, 0.25], [-0.5, 0.25]]},
        "fixed": [{"vertices": [[-5.0, -1.0], [5.0, -1.0], [5.0, 0.0], [-5.0, 0.0]]},
                  {"vertices": [[0.5, 0.25], [1.5, 0.1], [1.5, 0.4]]}],
        "start": {"x": 0.0, "y": 0.25, "phi": 0.0},
        "goal": {"x": -1.0, "y": 0.25, "phi": 0.0},
        "contacts": [{"type": "B", "mobile_vertex": 0, "fixed": 0, "fixed_edge": 2},
                     {"type": "A", "mobile_edge": 1, "fixed": 1, "fixed_vertex": 0}],
    }
    problem = make_problem(data)
    labels = [c.label() for c in problem.contacts]
    assert labels[0] == "B v0|f0.e2"
    for raw, label in zip(data["contacts"], labels, strict=True):
        m = LABEL.match(label)
        assert m is not None, label
        (mk, mi), (fk, fi) = ((k, v) for k, v in raw.items() if k.startswith(("mobile_", "fixed_")))
        assert m["mf"] == mk.removeprefix("mobile_")[0] and m["mi"] == str(mi)
        assert m["ff"] == fk.removeprefix("fixed_")[0] and m["fi"] == str(fi)
        assert m["type"] == raw["type"] and m["f"] == str(raw["fixed"])
