"""Potential functions [25]-[34] and their derivatives.

phi = gamma + beta + theta: the goal potential gamma [27], the agent-agent collision potential
beta [29] and the agent-obstacle potential theta [32]. beta and theta have the same form, so
one function serves both.
"""

from __future__ import annotations

from functools import lru_cache
from math import comb

import numpy as np


@lru_cache(maxsize=16)
def _step_coefficients(p: int) -> tuple[np.ndarray, float]:
    """Coefficients of int_0^u t^p (1-t)^p dt as a polynomial in u, and its value at u=1."""
    if p < 1:
        raise ValueError(f"smooth-step order p must be >= 1, got {p}")
    coef = np.zeros(2 * p + 2)
    for k in range(p + 1):
        coef[p + k + 1] = comb(p, k) * (-1) ** k / (p + k + 1)
    return coef, float(np.polynomial.polynomial.polyval(1.0, coef))


def _horner(x, coef):
    """numpy.polynomial.polynomial.polyval(x, coef) for an array x, the same operations in
    the same order (so the same values, bit for bit), without its per-call overhead (about
    20 us: smooth_step runs once per sub-step and pair set)."""
    value = coef[-1] + x * 0
    for c in coef[-2::-1]:
        value = c + value * x
    return value


def smooth_step(x, a: float, b: float, p: int = 2):
    """h(x, a, b) of K. D. Do (Automatica 2012), used in [29] and [32].

    0 for x <= a, 1 for x >= b, strictly increasing in between and p times continuously
    differentiable: h = int_a^x f(t-a) f(b-t) dt / int_a^b f(t-a) f(b-t) dt with f(t) = t^p.
    """
    coef, norm = _step_coefficients(p)
    u = np.minimum(np.maximum((np.asarray(x, dtype=float) - a) / (b - a), 0.0), 1.0)
    # h(u) = 1 - h(1 - u): evaluate the polynomial on the half near 0, where it is accurate,
    # so h stays within [0, 1] and increasing up to b
    lo = np.minimum(u, 1.0 - u)
    h_lo = _horner(lo, coef) / norm
    return np.where(u <= 0.5, h_lo, 1.0 - h_lo)


def smooth_step_derivative(x, a: float, b: float, p: int = 2):
    """dh/dx."""
    _, norm = _step_coefficients(p)
    u = (np.asarray(x, dtype=float) - a) / (b - a)
    inside = (u > 0) & (u < 1)
    uc = np.minimum(np.maximum(u, 0.0), 1.0)
    return np.where(inside, uc**p * (1 - uc) ** p / norm / (b - a), 0.0)


def repulsion(d, k: float, a: float, b: float, p: int = 2, d_floor: float = 1e-6):
    """beta [29] (or theta [32]) as a function of the gap d, and d(beta)/dd.

    beta = k (1 - h(Delta, a, b)) / Delta with Delta = d^2. It vanishes for d >= sqrt(b) and
    grows without bound as d -> 0. Gaps below ``d_floor`` (touching or penetration, which the
    guarded integrator never lets happen) are evaluated at ``d_floor`` so the push stays
    finite and keeps its direction.
    """
    d = np.maximum(np.asarray(d, dtype=float), d_floor)
    delta = d * d
    h = smooth_step(delta, a, b, p)
    dh = smooth_step_derivative(delta, a, b, p)
    value = k * (1.0 - h) / delta
    d_value_d_delta = k * (-dh * delta - (1.0 - h)) / (delta * delta)
    return value, 2.0 * d * d_value_d_delta


def wrap_angle(a):
    """Wrap angles to (-pi, pi]."""
    a = np.asarray(a, dtype=float)
    w = np.mod(a + np.pi, 2 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)
