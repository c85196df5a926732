"""Contact kinds: what a basic contact is, defined once per kind (Def. 1 and eqs. 1-3).

A kind names the features that meet and defines its C-face in every form the code uses: the ruling line in
numpy (:meth:`ContactKind.line`) and on plain floats with the contact point (:meth:`ContactKind.floats`, the
control-rate path), the exact gap as an expression for CasADi (:meth:`ContactKind.gap_expression`), the ruling
segments and the C-face's domain (Prop. 1, Def. 3), the sets contact detection compares, and the names used in
files, messages and legends. Every other module asks :func:`kind`; tests are parametrized over :data:`KINDS`.

A new kind is one module here (a :class:`ContactKind` subclass) and one entry in :data:`KINDS`.
"""

from __future__ import annotations

from synth.checks import show
from synth.errors import InputError
from synth.model.kinds.base import ContactFloats, ContactKind
from synth.model.kinds.edge_vertex import EDGE_VERTEX
from synth.model.kinds.vertex_edge import VERTEX_EDGE

#: Every kind by name, in the order detection reports them (type B first).
KINDS: dict[str, ContactKind] = {k.name: k for k in (VERTEX_EDGE, EDGE_VERTEX)}


def kind(name: str, what: str = "type") -> ContactKind:
    """The kind called ``name``; otherwise an :class:`~synth.errors.InputError` naming the argument (``what``), the
    value and the valid kinds."""
    try:
        return KINDS[name]
    except (KeyError, TypeError):
        valid = ", ".join(f"{k.name!r} (mobile {k.mobile_feature} against fixed {k.fixed_feature})"
                          for k in sorted(KINDS.values(), key=lambda k: k.name))
        raise InputError(f"{what} = {show(name)}; valid: {valid}") from None


__all__ = ["KINDS", "ContactFloats", "ContactKind", "kind"]
