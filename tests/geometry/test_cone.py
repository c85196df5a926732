"""The distance from a point to a finitely generated cone in R^3 (synth.geometry.cone), against first principles
(points of the cone, exact projections) and an independent solver (scipy's non-negative least squares)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import nnls

from synth.errors import InputError
from synth.geometry.cone import cone_distance

from ..strategies import SETTINGS

#: Coordinates: 0 or of magnitude 1e-6 to 10 (scipy's nnls, the independent solver, loses columns of 1e-167).
finite = st.one_of(st.just(0.0), st.floats(1e-6, 10.0), st.floats(-10.0, -1e-6))


@st.composite
def cones(draw: st.DrawFn, m_max: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Generators (3, m), m in 0..m_max, and a target; some generators repeated or parallel, as the cone edges of
    contacts with parallel normals are."""
    m = draw(st.integers(0, m_max))
    cols = [np.array(draw(st.tuples(finite, finite, finite))) for _ in range(m)]
    if m >= 2 and draw(st.booleans()):
        cols[1] = draw(st.floats(0.1, 3.0)) * cols[0]  # parallel pair
    G = np.array(cols).T if cols else np.zeros((3, 0))
    t = np.array(draw(st.tuples(finite, finite, finite)))
    return G, t


@settings(**{**SETTINGS, "max_examples": 300})
@given(cones())
def test_distance_is_the_non_negative_least_squares_residual(c: tuple[np.ndarray, np.ndarray]) -> None:
    G, t = c
    expected = nnls(G, t)[1] if G.shape[1] else float(np.linalg.norm(t))
    assert cone_distance(G, t) == pytest.approx(expected, rel=1e-9, abs=1e-9 * (1.0 + float(np.linalg.norm(t))))


@settings(**SETTINGS)
@given(cones(), st.lists(st.floats(0.0, 5.0), min_size=8, max_size=8))
def test_points_of_the_cone_are_at_distance_zero(c: tuple[np.ndarray, np.ndarray], x: list[float]) -> None:
    G, _ = c
    t = G @ np.array(x[: G.shape[1]])
    scale = 1.0 + float(np.abs(G).sum()) * 5.0
    assert cone_distance(G, t) <= 1e-12 * scale


def test_distance_to_a_quadrant_is_the_distance_to_its_projection() -> None:
    G = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])  # the quadrant x, y >= 0 of the plane z = 0
    assert cone_distance(G, np.array([-1.0, 2.0, 3.0])) == pytest.approx(math.sqrt(10.0), rel=1e-15)  # to (0, 2, 0)
    assert cone_distance(G, np.array([-1.0, -2.0, 3.0])) == pytest.approx(math.sqrt(14.0), rel=1e-15)  # to 0
    assert cone_distance(G, np.array([1.0, 2.0, 0.0])) == 0.0


def test_a_point_behind_a_pointed_cone_is_at_its_own_norm() -> None:
    # four cone edges n' +- mu v_f of two contacts, all with a positive z: the cone lies in z >= 0
    G = np.array([[0.3, -0.3, 0.2, -0.2], [0.1, 0.1, -0.4, -0.4], [1.0, 1.0, 1.0, 1.0]])
    t = np.array([0.05, -0.02, -2.0])
    assert cone_distance(G, t) == pytest.approx(float(np.linalg.norm(t)), rel=1e-15)


@pytest.mark.parametrize("scale", [1e-9, 1e-3, 1.0, 1e3, 1e9])
def test_distance_scales_with_target_and_generators(scale: float) -> None:
    G = np.array([[0.3, -0.3, 0.2, -0.2], [0.1, 0.1, -0.4, -0.4], [1.0, 1.0, 1.0, 1.0]])  # in z >= 0
    t = np.array([2.0, 0.5, 0.3])  # outside: nearest a face
    d = cone_distance(G, t)
    assert d > 0.0
    assert cone_distance(G, scale * t) == pytest.approx(scale * d, rel=1e-12)
    assert cone_distance(scale * G, t) == pytest.approx(d, rel=1e-12)


@pytest.mark.parametrize("scale", [1e-300, 1e-200, 1e200, 1e300])
def test_generators_of_any_magnitude_span_the_same_cone(scale: float) -> None:
    """Generators scaled by 1e-300 .. 1e300 (their squares under- or overflow): the same distances."""
    G = np.array([[0.3, -0.3, 0.2, -0.2], [0.1, 0.1, -0.4, -0.4], [1.0, 1.0, 1.0, 1.0]])
    for t in (np.array([2.0, 0.5, 0.3]), np.array([0.05, -0.02, -2.0]), np.array([0.1, 0.0, 1.0])):
        assert cone_distance(scale * G, t) == pytest.approx(cone_distance(G, t), rel=1e-12, abs=1e-15)


@pytest.mark.parametrize(("G", "t", "what"), [
    (np.zeros((2, 3)), np.zeros(3), "shape"),
    (np.zeros((3, 2)), np.zeros(2), "shape"),
    (np.full((3, 2), np.nan), np.zeros(3), "finite"),
])
def test_bad_input_is_refused_with_the_reason(G: np.ndarray, t: np.ndarray, what: str) -> None:
    with pytest.raises(InputError, match=what):
        cone_distance(G, t)
