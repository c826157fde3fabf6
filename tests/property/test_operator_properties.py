"""Property-based tests of operator consistency (hypothesis)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from partflow import DegenerateNeighbourhoodError
from partflow.arrangements import perturbed_lattice
from partflow.operators import Box, build_operators, weight

clouds = st.fixed_dictionaries({
    "n": st.integers(6, 14),
    # Bounded lattices with alpha > 0.6 occasionally give corner particles an SD condition
    # number above the documented 1e8 limit (a genuinely degenerate neighbourhood), so the
    # "non-degenerate cloud" strategy stops at 0.6.
    "alpha": st.floats(0.0, 0.6),
    "seed": st.integers(0, 2**31 - 1),
    "factor": st.floats(3.0, 4.5),
})
quadratic = st.lists(st.floats(-10.0, 10.0), min_size=6, max_size=6)


def _cloud(c, dimension, scale=1.0, shift=0.0):
    pts = perturbed_lattice(c["n"], c["alpha"], c["seed"], dimension) * scale + shift
    margin = scale / c["n"]
    box = Box((shift - margin,) * dimension, (shift + scale + margin,) * dimension, (False,) * dimension)
    return pts, box, c["factor"] * scale / c["n"]


@given(clouds, quadratic, st.floats(0.01, 100.0))
def test_sd_reproduces_quadratics_exactly_in_2d(c, coef, scale):
    pts, box, r_e = _cloud(c, 2, scale)
    x, y = pts[:, 0], pts[:, 1]
    a0, ax, ay, axx, axy, ayy = coef
    phi = a0 + ax * x + ay * y + axx * x * x + axy * x * y + ayy * y * y
    ops = build_operators(pts, r_e, method="sd", box=box)
    grad = ops.apply_gradient(phi)
    lap = ops.apply_laplacian(phi)
    data_scale = np.abs(phi).max() + 1e-300
    tol = 1e-9 * data_scale
    np.testing.assert_allclose(grad[:, 0], ax + 2 * axx * x + axy * y, atol=tol / r_e)
    np.testing.assert_allclose(grad[:, 1], ay + axy * x + 2 * ayy * y, atol=tol / r_e)
    np.testing.assert_allclose(lap, np.full_like(x, 2 * axx + 2 * ayy), atol=tol / r_e**2)


@given(clouds, quadratic, st.floats(0.01, 100.0))
def test_sd_reproduces_quadratics_exactly_in_1d(c, coef, scale):
    c = dict(c, n=c["n"] * 3)
    pts, box, r_e = _cloud(c, 1, scale)
    x = pts[:, 0]
    phi = coef[0] + coef[1] * x + coef[2] * x * x
    ops = build_operators(pts, r_e, method="sd", box=box)
    tol = 1e-9 * (np.abs(phi).max() + 1e-300)
    np.testing.assert_allclose(ops.apply_gradient(phi)[:, 0], coef[1] + 2 * coef[2] * x, atol=tol / r_e)
    np.testing.assert_allclose(ops.apply_laplacian(phi), np.full_like(x, 2 * coef[2]), atol=tol / r_e**2)


@pytest.mark.parametrize("method", ["ps", "sd"])
@given(c=clouds, shift=st.floats(-50.0, 50.0))
def test_translation_invariance(method, c, shift):
    pts, box, r_e = _cloud(c, 2)
    moved, moved_box, _ = _cloud(c, 2, shift=shift)
    a = build_operators(pts, r_e, method=method, box=box)
    b = build_operators(moved, r_e, method=method, box=moved_box)
    for m1, m2 in zip((a.laplacian, *a.gradient), (b.laplacian, *b.gradient), strict=True):
        scale = abs(m1).max()
        assert abs(m1 - m2).max() <= 1e-7 * scale


@pytest.mark.parametrize("method", ["ps", "sd"])
@given(c=clouds, angle=st.floats(0.0, 2 * np.pi))
def test_laplacian_rotation_invariance(method, c, angle):
    pts, _, r_e = _cloud(c, 2)
    centred = pts - 0.5
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    turned = centred @ rot.T
    box = Box((-1.0, -1.0), (1.0, 1.0), (False, False))
    a = build_operators(centred, r_e, method=method, box=box, gradient=False)
    b = build_operators(turned, r_e, method=method, box=box, gradient=False)
    scale = abs(a.laplacian).max()
    assert abs(a.laplacian - b.laplacian).max() <= 1e-7 * scale


@given(n=st.integers(8, 20), factor=st.floats(1.05, 3.9), dimension=st.sampled_from([1, 2]))
def test_ps_on_uniform_lattice_equals_closed_form_stencil(n, factor, dimension):
    """On a periodic lattice of spacing h the PS Laplacian row is 2d w_k/(r_k^2 sum w)."""
    pts = perturbed_lattice(n, 0.0, 0, dimension)
    h = 1.0 / n
    r_e = factor * h
    ops = build_operators(pts, r_e, method="ps", box=Box.unit(dimension, True), gradient=False)
    reach = int(np.ceil(factor))
    offsets = np.array(np.meshgrid(*[np.arange(-reach, reach + 1)] * dimension, indexing="ij")).reshape(dimension, -1).T
    r = np.linalg.norm(offsets, axis=1) * h
    w = weight(r, r_e)
    keep = w > 0
    coeff = 2 * dimension * w[keep] / r[keep] ** 2 / w.sum()
    row = ops.laplacian.getrow(0).toarray().ravel()
    expected = np.zeros(pts.shape[0])
    for off, cval in zip(offsets[keep], coeff, strict=True):
        j = off[0] % n if dimension == 1 else (off[0] % n) * n + off[1] % n
        expected[j] += cval
    expected[0] -= coeff.sum()
    np.testing.assert_allclose(row, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


@given(r=st.lists(st.floats(0.0, 10.0), min_size=1, max_size=50), r_e=st.floats(0.01, 5.0))
def test_weight_non_negative_and_zero_beyond_radius(r, r_e):
    dist = np.asarray(r)
    w = weight(dist, r_e)
    assert np.all(w >= 0)
    assert np.all(w[dist > r_e] == 0)
    assert np.all(w[dist == 0] == 0)


@given(n=st.integers(6, 30), seed=st.integers(0, 1000), angle=st.floats(0, np.pi))
def test_degenerate_collinear_clouds_raise_the_documented_error(n, seed, angle):
    rng = np.random.default_rng(seed)
    s = np.sort(rng.random(n))
    pts = 0.5 + 0.4 * np.column_stack([(s - 0.5) * np.cos(angle), (s - 0.5) * np.sin(angle)])
    with pytest.raises(DegenerateNeighbourhoodError) as info:
        build_operators(pts, 0.45, method="sd", box=Box.unit(2, False))
    err = info.value
    assert 0 <= err.index < n
    assert err.position == tuple(pts[err.index])
    assert f"particle {err.index} at" in str(err)
