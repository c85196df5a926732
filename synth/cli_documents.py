"""The bodies of the command line's JSON documents that are built from the model (not from a result object with
its own ``to_dict``): ``synth geometry``."""

from __future__ import annotations

from typing import Any


def _vec(a: Any) -> list[float]:
    return [float(x) for x in a]


def geometry_dict(problem: Any) -> dict[str, Any]:
    """The body of the ``synth geometry`` document."""
    from synth.geometry.cedge import c_edge_tangent
    from synth.geometry.contact import contact_geometries

    gs = contact_geometries(problem)
    out: dict[str, Any] = {"problem": problem.path, "rho": problem.rho, "contacts": []}
    for spec, g in zip(problem.contacts, gs, strict=True):
        out["contacts"].append({
            "label": spec.label(), "type": g.type, "feature": spec.describe(), "mu": g.mu, "gap": g.gap,
            "inside_edge": g.inside_edge(problem.tol), "edge_param": g.edge_param, "psi_W_rad": g.psi, "D": g.D,
            "c": _vec(g.c), "n": _vec(g.n), "r": _vec(g.r), "n_prime": _vec(g.n_prime), "n_hat": _vec(g.n_hat),
            "t_r": _vec(g.t_r), "t_p": _vec(g.t_p), "t_s": _vec(g.t_s), "t_q": _vec(g.t_q),
            "friction_vector": _vec(g.v_f),
            "e_plus": _vec(g.e_plus), "e_minus": _vec(g.e_minus),
            "ne_plus": g.ne_plus, "ne_minus": g.ne_minus,
        })
    if len(gs) == 2:
        out["c_edge_tangent"] = _vec(c_edge_tangent(gs[0], gs[1], problem.p2 - problem.p1))
    return out
