"""How tests compare floating-point numbers (docs/testing.md, "Numbers made on another CPU").

The rule: **bit equality only between numbers made in one run on one machine** (two paths of
this suite that must agree, a render and its rerun). Against data shipped with the suite (the
spectral basis, the conformance set, the baselines) or written into a test, a number made by a
library here (NumPy, SciPy, colour-science, OpenBLAS, XLA) is compared within a tolerance in
ulps whose reason is written beside it and derived from the computation: a reduction of n
terms, an interpolation, a transcendental function's accuracy, an XLA fusion. Another x86-64
CPU takes other code paths with the same inputs (NumPy's SIMD dispatch and its SVML functions
on AVX-512, OpenBLAS's kernel for the CPU, XLA CPU's vector width and FMA contraction), and
each path rounds within its own bound of the exact value: two of them differ by up to the sum.

`make test` runs the checks of shipped data and the gate a second time one instruction-set
level below the machine's (`tests/other_isa.py`), the supported switches of NumPy and XLA."""

import numpy as np

EPS64 = float(np.finfo(np.float64).eps)


def gamma(n: int, eps: float = EPS64) -> float:
    """gamma_n = n u / (1 - n u), u = eps / 2: the relative bound of n rounded operations in a
    row, e.g. a sum or a dot product of n + 1 terms in any order (Higham, Accuracy and
    Stability of Numerical Algorithms, 2nd ed., Lemma 3.1 and eq. 3.5), on the sum of the
    terms' magnitudes."""
    u = 0.5 * eps
    return n * u / (1.0 - n * u)


def within(got, want, bound) -> np.ndarray:
    """|got - want| <= bound elementwise, (got, want and bound broadcast; NaN is never within)."""
    got, want = np.asarray(got, np.float64), np.asarray(want, np.float64)
    return np.abs(got - want) <= bound


def ulps(got, want) -> np.ndarray:
    """|got - want| in units of the spacing of float64 at |want| (one ulp of the expected)."""
    want = np.asarray(want, np.float64)
    return np.abs(np.asarray(got, np.float64) - want) / np.spacing(np.abs(want))


# Sprague's coefficients (CIE 167:2005, Table V; Westland, Ripamonti & Cheung 2012, §5.2), as
# colour-science's SpragueInterpolator applies them: the five polynomial coefficients of an
# interval from six samples (over 24), and the two extra points at each end (over 209).
SPRAGUE_W = np.array(
    [
        (2, -16, 0, 16, -2, 0),
        (-1, 16, -30, 16, -1, 0),
        (-9, 39, -70, 66, -33, 7),
        (13, -64, 126, -124, 61, -12),
        (-5, 25, -50, 50, -25, 5),
    ],
    np.float64,
)
SPRAGUE_C = np.array(
    [
        (884, -1960, 3033, -2648, 1080, -180),
        (508, -540, 488, -367, 144, -24),
        (-24, 144, -367, 488, -540, 508),
        (-180, 1080, -2648, 3033, -1960, 884),
    ],
    np.float64,
)
POW_ULPS = 4.0  # NumPy's power: SVML on AVX-512 (its dispatch's ULP budget), libm elsewhere


def sprague_rounding_bound(xp, yp, x) -> np.ndarray:
    """The largest difference two machines' evaluations of Sprague interpolation (as
    colour-science computes it: samples yp at uniform xp, read at x) can show, per x.

    Per value y = r_i + sum_k a_k X^k (k = 1..5), a_k = (W r)_k / 24 from six samples r:
    - a_k: a 6-term dot product through BLAS (dgemm), whose kernel and summation order follow
      the CPU: each machine within gamma_6 of the exact sum of |W_kj r_j| / 24; the two extra
      samples at each end, 6-term sums over 209, carry gamma_6 of theirs into r;
    - X^k: NumPy's power, within POW_ULPS ulps of X^k on each machine;
    - a_k X^k: one product (eps/2 each side of its rounding, with different inputs);
    - the sum of r_i and five products: gamma_5 of the magnitudes on each machine.
    X = (x - xp_i) / (xp_{i+1} - xp_i) is correctly rounded everywhere (IEEE division and
    subtraction): the same on every machine."""
    xp, yp, x = (np.asarray(v, np.float64) for v in (xp, yp, x))
    # the samples extended by two at each end, as the interpolator extends them, and the bound
    # on each extra sample's difference between machines
    step = xp[1] - xp[0]
    xe = np.concatenate([xp[0] - step * np.array([2.0, 1.0]), xp, xp[-1] + step * np.array(
        [1.0, 2.0])])  # fmt: skip
    ends = np.stack([yp[:6], yp[:6], yp[-6:], yp[-6:]])
    extra = np.sum(SPRAGUE_C * ends, axis=1) / 209.0
    extra_diff = 2.0 * gamma(6) * np.sum(np.abs(SPRAGUE_C * ends), axis=1) / 209.0
    r = np.concatenate([extra[:2], yp, extra[2:]])
    dr = np.concatenate([extra_diff[:2], np.zeros_like(yp), extra_diff[2:]])
    i = np.searchsorted(xe, x) - 1
    X = (x - xe[i]) / (xe[i + 1] - xe[i])
    idx = i[None, :] + np.arange(-2, 4)[:, None]  # r[i-2] ... r[i+3] (negative wraps, as there)
    r_win, drs = r[idx], dr[idx]
    a = SPRAGUE_W @ r_win / 24.0
    a_mag = np.abs(SPRAGUE_W) @ np.abs(r_win) / 24.0
    da = 2.0 * gamma(6) * a_mag + np.abs(SPRAGUE_W) @ drs / 24.0
    Xk = X[None, :] ** np.arange(1, 6)[:, None]
    terms = np.abs(a) * Xk
    d_terms = da * Xk + 2.0 * POW_ULPS * EPS64 * terms + EPS64 * terms
    mags = np.abs(r[i]) + terms.sum(axis=0)
    return d_terms.sum(axis=0) + 2.0 * gamma(5) * mags + dr[i]
