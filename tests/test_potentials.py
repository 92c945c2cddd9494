"""Tests of rect_platoon.core.potentials: smooth step, its derivative, repulsion, wrap_angle.

Oracles: the reference values and closed forms of FORMULAS.md section 2, the defining
integral of the smooth step evaluated by Gauss-Legendre quadrature (exact for polynomials),
and central finite differences.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from bits import same_bits
from hypothesis import given, settings
from hypothesis import strategies as st

from rect_platoon.core.potentials import (
    repulsion,
    smooth_step,
    smooth_step_derivative,
    wrap_angle,
)

PI = math.pi
FAST = settings(max_examples=300, deadline=None)

finite = dict(allow_nan=False, allow_infinity=False)


@st.composite
def intervals(draw):
    a = draw(st.floats(-5, 5, **finite))
    w = draw(st.floats(1e-2, 10, **finite))
    return a, a + w


orders = st.integers(1, 5)


# --------------------------------------------------------------------------------------------
# smooth_step
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("p,expected", [(1, 0.156250), (2, 0.103516), (3, 0.070557)])
def test_smooth_step_reference_values(p, expected):
    assert float(smooth_step(0.25, 0.0, 1.0, p)) == pytest.approx(expected, abs=1e-6)


@pytest.mark.parametrize("p", [1, 2, 3, 4, 5])
def test_smooth_step_half_is_half(p):
    assert float(smooth_step(0.5, 0.0, 1.0, p)) == pytest.approx(0.5, abs=1e-12)
    # the midpoint of any interval, too
    assert float(smooth_step(2.0, -1.0, 5.0, p)) == pytest.approx(0.5, abs=1e-12)


def test_smooth_step_default_order_is_two():
    assert float(smooth_step(0.25, 0.0, 1.0)) == pytest.approx(0.103516, abs=1e-6)


@given(ab=intervals(), p=orders, t=st.floats(0, 100, **finite))
@FAST
def test_smooth_step_saturates_outside(ab, p, t):
    a, b = ab
    assert float(smooth_step(a - t, a, b, p)) == 0.0
    assert float(smooth_step(b + t, a, b, p)) == pytest.approx(1.0, abs=1e-12)
    assert float(smooth_step_derivative(a - t, a, b, p)) == 0.0
    assert float(smooth_step_derivative(b + t, a, b, p)) == 0.0


@given(
    ab=intervals(), p=orders, u1=st.floats(-0.5, 1.5, **finite), u2=st.floats(-0.5, 1.5, **finite)
)
@settings(max_examples=1000, deadline=None)
def test_smooth_step_monotone(ab, p, u1, u2):
    a, b = ab
    lo, hi = sorted((u1, u2))
    x1, x2 = a + lo * (b - a), a + hi * (b - a)
    h1, h2 = float(smooth_step(x1, a, b, p)), float(smooth_step(x2, a, b, p))
    assert 0.0 <= h1 <= 1.0 + 1e-11 and 0.0 <= h2 <= 1.0 + 1e-11
    assert h1 <= h2 + 1e-11
    # strictly increasing inside (a, b), well away from the flat ends
    if 0.05 < lo and hi < 0.95 and hi - lo > 1e-3:
        assert h1 < h2


@given(u=st.floats(0, 1, **finite))
@FAST
def test_smooth_step_closed_forms(u):
    assert float(smooth_step(u, 0.0, 1.0, 1)) == pytest.approx(3 * u**2 - 2 * u**3, abs=1e-12)
    assert float(smooth_step(u, 0.0, 1.0, 2)) == pytest.approx(
        10 * u**3 - 15 * u**4 + 6 * u**5, abs=1e-12
    )
    # on a shifted, scaled interval the same closed form holds in u = (x - a) / (b - a)
    a, b = -2.0, 1.5
    assert float(smooth_step(a + u * (b - a), a, b, 1)) == pytest.approx(
        3 * u**2 - 2 * u**3, abs=1e-12
    )


@pytest.mark.parametrize("p", [1, 2, 3, 4, 5])
def test_smooth_step_matches_defining_integral(p):
    # h(x) = int_a^x (t-a)^p (b-t)^p dt / int_a^b (t-a)^p (b-t)^p dt, by Gauss-Legendre
    a, b = 0.3, 2.1
    nodes, weights = np.polynomial.legendre.leggauss(p + 2)  # exact up to degree 2p + 3

    def integral(x):
        t = a + (x - a) * (nodes + 1) / 2
        return (x - a) / 2 * np.sum(weights * (t - a) ** p * (b - t) ** p)

    xs = np.linspace(a, b, 41)
    expected = np.array([integral(x) for x in xs]) / integral(b)
    np.testing.assert_allclose(smooth_step(xs, a, b, p), expected, atol=1e-12)


@given(ab=intervals(), p=orders, u=st.floats(0, 1, **finite))
@FAST
def test_smooth_step_antisymmetry(ab, p, u):
    # f(t-a) f(b-t) is symmetric about the midpoint, so h(a + b - x) = 1 - h(x)
    a, b = ab
    x = a + u * (b - a)
    assert float(smooth_step(a + b - x, a, b, p)) == pytest.approx(
        1.0 - float(smooth_step(x, a, b, p)), abs=1e-9
    )


def test_smooth_step_bounded_and_monotone_near_b():
    u = np.linspace(0.99, 1.0, 100001)
    for p in (2, 3, 4, 5):
        h = smooth_step(u, 0.0, 1.0, p)
        assert np.all(h <= 1.0)
        assert np.all(np.diff(h) >= 0)
    d = math.sqrt(0.5) * np.linspace(0.99, 1.0, 100001)
    for p in (2, 3, 4, 5):
        value, _ = repulsion(d, 1e-5, 0.0, 0.5, p)
        assert np.all(value >= 0)


def test_smooth_step_rejects_order_zero():
    with pytest.raises(ValueError):
        smooth_step(0.5, 0.0, 1.0, 0)


def test_smooth_step_vectorised():
    x = np.array([[-1.0, 0.25], [0.5, 2.0]])
    np.testing.assert_allclose(
        smooth_step(x, 0.0, 1.0, 1), [[0.0, 0.15625], [0.5, 1.0]], atol=1e-12
    )


# --------------------------------------------------------------------------------------------
# smooth_step_derivative
# --------------------------------------------------------------------------------------------
@given(ab=intervals(), p=orders, u=st.floats(1e-3, 1 - 1e-3, **finite))
@settings(max_examples=1000, deadline=None)
def test_smooth_step_derivative_finite_differences(ab, p, u):
    a, b = ab
    x = a + u * (b - a)
    h = 1e-6 * (b - a)
    fd = (float(smooth_step(x + h, a, b, p)) - float(smooth_step(x - h, a, b, p))) / (2 * h)
    dh = float(smooth_step_derivative(x, a, b, p))
    assert dh == pytest.approx(fd, rel=1e-5, abs=1e-5 / (b - a))
    assert dh > 0


@pytest.mark.parametrize("p", [1, 2, 3])
def test_smooth_step_derivative_closed_form(p):
    u = np.linspace(0.01, 0.99, 99)
    expected = {1: 6 * u * (1 - u), 2: 30 * u**2 * (1 - u) ** 2, 3: 140 * u**3 * (1 - u) ** 3}[p]
    np.testing.assert_allclose(smooth_step_derivative(u, 0.0, 1.0, p), expected, atol=1e-12)
    # chain rule on the interval [1, 3]: dh/dx = dh/du / 2
    np.testing.assert_allclose(
        smooth_step_derivative(1 + 2 * u, 1.0, 3.0, p), expected / 2, atol=1e-12
    )


@pytest.mark.parametrize("p", [1, 2, 3, 4, 5])
def test_smooth_step_derivative_general_form_and_ends(p):
    # dh/du = u^p (1-u)^p / B(p+1, p+1), 1 / B(p+1, p+1) = (2p+1)! / (p!)^2; it vanishes
    # like eps^p at both ends (C^p)
    c = math.factorial(2 * p + 1) / math.factorial(p) ** 2
    u = np.concatenate([[1e-4, 1e-3], np.linspace(0.05, 0.95, 19), [1 - 1e-3, 1 - 1e-4]])
    np.testing.assert_allclose(
        smooth_step_derivative(u, 0.0, 1.0, p), c * u**p * (1 - u) ** p, rtol=1e-9
    )
    assert float(smooth_step_derivative(0.0, 0.0, 1.0, p)) == 0.0
    assert float(smooth_step_derivative(1.0, 0.0, 1.0, p)) == 0.0


# --------------------------------------------------------------------------------------------
# repulsion
# --------------------------------------------------------------------------------------------
@st.composite
def repulsion_params(draw):
    k = draw(st.floats(1e-6, 10, **finite))
    b = draw(st.floats(0.05, 4, **finite))
    a = draw(st.sampled_from([0.0, 0.0, 0.1, 0.5])) * b
    p = draw(orders)
    return k, a, b, p


@given(params=repulsion_params(), t=st.floats(0, 50, **finite))
@FAST
def test_repulsion_zero_outside(params, t):
    k, a, b, p = params
    d = math.sqrt(b) * (1 + 1e-12) + t
    value, deriv = repulsion(d, k, a, b, p)
    assert float(value) == 0.0
    assert float(deriv) == 0.0


@given(params=repulsion_params(), u=st.floats(1e-3, 0.99, **finite))
@FAST
def test_repulsion_positive_inside(params, u):
    k, a, b, p = params
    d = u * math.sqrt(b)
    value, deriv = repulsion(d, k, a, b, p)
    assert float(value) > 0
    assert float(deriv) < 0


@pytest.mark.parametrize("p", [1, 2, 3])
@pytest.mark.parametrize("a", [0.0, 0.1])
def test_repulsion_monotone_decreasing(p, a):
    k, b = 1e-5, 0.5
    d = np.geomspace(1e-5, math.sqrt(b) * (1 - 1e-3), 4000)
    value, deriv = repulsion(d, k, a, b, p)
    assert np.all(np.diff(value) < 0)
    assert np.all(deriv < 0)


@pytest.mark.parametrize("p", [1, 2, 3])
@pytest.mark.parametrize("a", [0.0, 0.1])
def test_repulsion_unbounded_near_zero(p, a):
    k, b = 1e-5, 0.5
    # beta ~ k / d^2 as d -> 0 (h(d^2) -> 0): it grows without bound
    for d in (1e-2, 1e-3, 1e-4, 1e-5):
        value, _ = repulsion(d, k, a, b, p)
        assert float(value) * d * d == pytest.approx(k, rel=1e-3)
    v = [float(repulsion(d, k, a, b, p)[0]) for d in (1e-3, 1e-4, 1e-5)]
    assert v[1] > 99 * v[0] and v[2] > 99 * v[1]


@pytest.mark.parametrize("p", [1, 2])
def test_repulsion_closed_form(p):
    # beta = k (1 - h(d^2)) / d^2, with h written out from the closed forms of FORMULAS.md
    k, a, b = 2.5, 0.1, 0.9
    d = np.linspace(0.05, 1.2, 200)
    u = np.clip((d * d - a) / (b - a), 0, 1)
    h = 3 * u**2 - 2 * u**3 if p == 1 else 10 * u**3 - 15 * u**4 + 6 * u**5
    value, _ = repulsion(d, k, a, b, p)
    np.testing.assert_allclose(value, k * (1 - h) / (d * d), rtol=1e-10, atol=1e-14)


@given(params=repulsion_params(), u=st.floats(0.02, 0.99, **finite))
@settings(max_examples=1000, deadline=None)
def test_repulsion_derivative_finite_differences(params, u):
    k, a, b, p = params
    d = u * math.sqrt(b)
    h = 1e-6 * d
    fd = (float(repulsion(d + h, k, a, b, p)[0]) - float(repulsion(d - h, k, a, b, p)[0])) / (2 * h)
    deriv = float(repulsion(d, k, a, b, p)[1])
    scale = k / d**3  # the size of the derivative near d
    assert deriv == pytest.approx(fd, rel=1e-5, abs=1e-6 * scale)


def test_repulsion_floor_keeps_push_finite_and_directed():
    k, a, b = 1e-5, 0.0, 0.5
    v_floor, d_floor = repulsion(1e-6, k, a, b)
    for d in (0.0, -0.3, 1e-9):
        v, dv = repulsion(d, k, a, b)
        assert np.isfinite(v) and np.isfinite(dv)
        assert float(v) == float(v_floor) and float(dv) == float(d_floor)
        assert float(dv) < 0


def test_repulsion_vectorised():
    d = np.array([[0.1, 0.3], [0.8, 2.0]])
    value, deriv = repulsion(d, 1.0, 0.0, 0.5)
    assert value.shape == d.shape and deriv.shape == d.shape
    for idx in np.ndindex(d.shape):
        v, dv = repulsion(d[idx], 1.0, 0.0, 0.5)
        assert value[idx] == float(v) and deriv[idx] == float(dv)
    assert value[1, 0] == 0.0 and value[1, 1] == 0.0  # 0.8 > sqrt(0.5)


# --------------------------------------------------------------------------------------------
# wrap_angle
# --------------------------------------------------------------------------------------------
@given(a=st.floats(-1e6, 1e6, **finite))
@settings(max_examples=2000, deadline=None)
def test_wrap_angle_range_and_period(a):
    w = float(wrap_angle(a))
    assert -PI < w <= PI
    k = round((a - w) / (2 * PI))
    assert abs(a - w - 2 * PI * k) <= 1e-15 * max(1.0, abs(a)) * 8


@given(a=st.floats(-PI, PI, **finite))
@FAST
def test_wrap_angle_identity_inside(a):
    w = float(wrap_angle(a))
    if a == -PI:
        assert w == PI
    else:
        assert w == pytest.approx(a, abs=1e-15)


def test_wrap_angle_explicit():
    a = np.array([0.0, PI, -PI, 3 * PI, -3 * PI, 2 * PI, -1.5 * PI, 1.5 * PI, 7.0, -7.0])
    expected = np.array(
        [0.0, PI, PI, PI, PI, 0.0, 0.5 * PI, -0.5 * PI, 7.0 - 2 * PI, -7.0 + 2 * PI]
    )
    np.testing.assert_allclose(wrap_angle(a), expected, atol=1e-14)
    assert wrap_angle(a).shape == a.shape


@pytest.mark.parametrize("p", [1, 2, 3, 4, 6])
def test_the_compiled_repulsion_slope_is_the_numpy_one(p):
    # kernels.repulsion_slope (compiled) against potentials.repulsion's slope: bit for bit
    # for p = 1 and 2 (the default: only +, -, * and /, the same operations in the same
    # order), within rounding for the higher orders (numpy's power against libm's pow);
    # zero from sqrt(b) on, the floor of 1e-6 m below it, over gaps across the whole range
    from rect_platoon.core import kernels

    if not kernels.HAVE_NUMBA:
        pytest.skip("numba is not installed")
    rng = np.random.default_rng(p)
    for k, a, b in [(1e-5, 0.0, 0.5), (1e-3, 0.1, 2.0), (2.0, 0.0, 0.09), (1.0, 0.04, 0.05)]:
        edges = [0.0, 1e-7, 1e-6, math.sqrt(a), math.sqrt(b), np.nextafter(math.sqrt(b), 0)]
        d = np.concatenate([rng.uniform(0, 1.2 * math.sqrt(b), 5000), rng.uniform(0, 1e-5, 500),
                            edges])  # fmt: skip
        got = kernels.repulsion_slope(d, k, a, b, p)
        want = np.zeros(len(d))
        near = d < math.sqrt(b)
        want[near] = repulsion(d[near], k, a, b, p)[1]
        if p <= 2:
            assert same_bits(got, want)
        else:
            np.testing.assert_allclose(got, want, rtol=1e-14, atol=0)
        assert np.all(got[~near] == 0) and np.all(got[near] < 0)
