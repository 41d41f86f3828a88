"""The arbitrary-precision formulation ("mpmath") of the per-ray API: the same orbit integrals
as the elliptic formulation, in mpmath at a chosen number of digits, for spot checks of any ray.
Slow (a Python loop over rays) and written to be obviously right: no float64 anywhere between
the inputs, converted exactly, and the result, rounded once.

Per ray (docs/physics.md §5, §12): the radial observer's Killing energy E_o and dr/dtau = u_r
at r_obs; the backward tangent K = d - u of the unit direction d = -cos(alpha) e_out +
sin(alpha) e_phi has Killing energy E = E_o + u_r cos(alpha), dr/dlambda = k_r = -(E_o
cos(alpha) + u_r) and r dphi/dlambda = sin(alpha), so at the observer u0 = 1/r_obs and
v0 = du/dphi = -k_r / (r_obs sin(alpha)). The orbit P(u) = (du/dphi)^2 = R u^3 - u^2 + 1/b^2 is
written around the observer, x = u - u0:

    Q(x) = v0^2 + (3 R u0^2 - 2 u0) x + (3 R u0 - 1) x^2 + R x^3,

its roots by Cardano's form polished by Newton's method (`_cubic_roots`), real or complex by
the sign of the discriminant, the fate decided case by case (the table of docs/physics.md §5,
written out here independently of `analytic.fate`), and each leg int dx / sqrt(Q) = (2/sqrt
R) R_F(U12^2, U13^2, U23^2) by mpmath.elliprf (DLMF 19.29.4 with a unit fourth factor).
`pixel_mp` does the same for any pixel of a frame, the observer's tetrad built in mpmath."""

import math

import mpmath as mp
import numpy as np

import scene as sc
from scene import Status

S, H, X, O = (int(s) for s in (Status.SPHERE, Status.HOLE, Status.ESCAPE, Status.OTHER_UNIVERSE))
DIGITS = 40  # default: 25 digits are tested against closed forms (tests/test_mpmath.py)


def observer_mp(kind, r, r_start, R):
    """(E_o, u_r) of a radial observer ("canonic", "rain", "fall" from rest at r_start) at
    radius r, mp numbers (docs/physics.md §2)."""
    return _OBSERVERS_MP[sc.radial_kind(kind)](mp.mpf(1) - R / r, r, r_start, R)


def _canonic_mp(h, r, r_start, R):
    return (mp.sqrt(h), mp.mpf(0)) if h > 0 else (mp.mpf(0), -mp.sqrt(-h))


def _rain_mp(h, r, r_start, R):
    return mp.mpf(1), -mp.sqrt(R / r)


def _fall_mp(h, r, r_start, R):
    return mp.sqrt(1 - R / r_start), -mp.sqrt(R / r - R / r_start)


# each radial kind's (E_o, u_r) in mpmath, as `scene.RadialKind.energy_and_velocity` in floats
_OBSERVERS_MP = {sc.CANONIC: _canonic_mp, sc.RAIN: _rain_mp, sc.FALL: _fall_mp}


def _fate(outward, real, inner, x_s, x2, x3):
    """The turning-point analysis (docs/physics.md §5), case by case; x_s = u_sphere - u0,
    x2 and x3 the turning points relative to the observer (real roots only)."""
    sphere_out, sphere_in = x_s < 0, x_s > 0
    if not real:
        return (S if sphere_out else X) if outward else (S if sphere_in else H)
    if not inner:
        return (S if sphere_out else X) if outward else (S if x_s <= x2 else X)
    if outward:
        return S if sphere_in or (sphere_out and x_s >= x3) else H
    return S if sphere_in else H


def _leg(lo, hi, roots, signs, R):
    """int_lo^hi dx / sqrt(Q(x)), Q = R prod(x - x_i), lo <= hi, each factor s_i (x - x_i)
    non-negative on the leg (or a complex-conjugate pair)."""
    if hi <= lo:
        return mp.mpf(0)
    Xs = [mp.sqrt(s * (hi - r)) for s, r in zip(signs, roots, strict=True)]
    Ys = [mp.sqrt(s * (lo - r)) for s, r in zip(signs, roots, strict=True)]
    d = hi - lo
    U12 = (Xs[0] * Xs[1] * Ys[2] + Ys[0] * Ys[1] * Xs[2]) / d
    U13 = (Xs[0] * Xs[2] * Ys[1] + Ys[0] * Ys[2] * Xs[1]) / d
    U23 = (Xs[1] * Xs[2] * Ys[0] + Ys[1] * Ys[2] * Xs[0]) / d
    return mp.re(2 * mp.elliprf(U12**2, U13**2, U23**2) / mp.sqrt(R))


def _cubic_roots(a, b, c, d):
    """The three roots (mp complex) of a x^3 + b x^2 + c x + d: Cardano's form (the cube root
    of the larger-magnitude branch, so nothing cancels there) polished by Newton's method on
    the cubic itself until the steps stop shrinking (quadratic convergence from ~the working
    precision: a few steps, also at a nearly double root once the error is below the
    roots' separation). mpmath.polyroots gives the same roots, ~5x slower."""
    p = (3 * a * c - b * b) / (3 * a * a)
    q = (2 * b**3 - 9 * a * b * c + 27 * a * a * d) / (27 * a**3)
    shift = -b / (3 * a)
    w = mp.sqrt(mp.mpc(q * q / 4 + p**3 / 27))
    s = -q / 2 + (w if mp.re(mp.conj(w) * q) <= 0 else -w)  # |s| >= |q|/2
    C = mp.cbrt(s) if s != 0 else mp.mpc(0)
    roots = []
    for k in range(3):
        Ck = C * mp.expjpi(mp.mpf(2 * k) / 3)
        t = Ck - p / (3 * Ck) if Ck != 0 else mp.cbrt(mp.mpc(-q))
        x = t + shift
        for _ in range(8):
            f = ((a * x + b) * x + c) * x + d
            df = (3 * a * x + 2 * b) * x + c
            if df == 0:
                break
            step = f / df
            x -= step
            if abs(step) <= mp.eps * max(abs(x), mp.eps):
                break
        roots.append(x)
    return roots


def orbit_mp(u0, v2, u_s, outward, R):
    """(status, dphi) of the backward ray from u0 = 1/r_obs with (du/dphi)^2 = v2 >= 0 there,
    moving outward (dr >= 0) or not, to the sphere at u_s (0: infinity), mp numbers in and out
    (dphi an mpf, 0 off the sphere). Statuses SPHERE, HOLE, ESCAPE; OTHER_UNIVERSE is the
    caller's."""
    c1 = 3 * R * u0**2 - 2 * u0
    c2 = 3 * R * u0 - 1
    a, b, c, d = R, c2, c1, v2
    disc = 18 * a * b * c * d - 4 * b**3 * d + b**2 * c**2 - 4 * a * c**3 - 27 * a**2 * d**2
    real = disc > 0  # three distinct real roots (b > b_c); a double root counts as not real
    roots = _cubic_roots(a, b, c, d)
    x_s = u_s - u0
    if real:
        x1, x2, x3 = sorted(mp.re(r) for r in roots)
        inner = x3 <= 0  # the observer lies beyond the apoapsis, else in [x1, x2]
        signs = (1, 1, 1) if inner else (1, -1, -1)
        rts = (x1, x2, x3)
    else:
        k = min(range(3), key=lambda i: abs(mp.im(roots[i])))
        pair = [roots[i] for i in range(3) if i != k]
        x2 = x3 = None
        inner = False
        signs = (1, 1, 1)
        rts = (mp.re(roots[k]), pair[0], pair[1])
    st = _fate(outward, real, inner, x_s, x2, x3)
    if st != S:
        return st, mp.mpf(0)
    zero = mp.mpf(0)
    if not real:
        legs = [(min(x_s, zero), max(x_s, zero))]
    elif not inner:
        if outward:
            legs = [(x_s, zero)]
        elif x_s > 0:  # inward, the sphere inside and beyond the periapsis
            legs = [(zero, x_s)]
        else:  # inward to the periapsis, then out to the sphere outside
            legs = [(zero, x2), (x_s, x2)]
    elif outward and x_s < 0:  # to the sphere outside within the apoapsis
        legs = [(x_s, zero)]
    elif outward:  # out to the apoapsis, then in to the sphere inside
        legs = [(x3, zero), (x3, x_s)] if x3 < 0 else [(zero, x_s)]
    else:
        legs = [(zero, x_s)]
    return st, sum((_leg(lo, hi, rts, signs, R) for lo, hi in legs), zero)


def ray_mp(alpha, r_obs, r_sphere, kind, r_start, R, digits=DIGITS):
    """(status, dphi as a Python float) of one ray of `reference.deflection`, in mpmath with
    `digits` decimal digits of working precision; the float inputs are converted exactly.
    The result is exact in float64 wherever the problem's own condition number (how much
    dphi moves per relative change of the inputs) is below about 10^(digits - 17): near a
    double root (b -> b_c, turning points sqrt(b/b_c - 1) apart) a relative eps in the
    orbit's constants moves dphi by ~ eps / (b/b_c - 1); float64 inputs put b/b_c - 1 at
    >= 1e-16 away from the photon sphere, so 40 digits leave > 23. At the photon sphere the
    orbit is set by du/dphi at the observer, which this path takes exactly."""
    with mp.workdps(digits):
        a, r, Rm = mp.mpf(alpha), mp.mpf(r_obs), mp.mpf(R)
        u_s = mp.mpf(0) if math.isinf(r_sphere) else 1 / mp.mpf(r_sphere)
        rst = None if r_start is None else mp.mpf(r_start)
        E_o, u_r = observer_mp(kind, r, rst, Rm)
        ca, sa = mp.cos(a), mp.sin(a)
        E = E_o + u_r * ca
        if r < Rm and E <= 0:
            return O, 0.0
        k_r = -(E_o * ca + u_r)
        u0 = 1 / r
        if sa == 0:  # radial (alpha = 0 exactly): no turning point, dphi = 0
            if k_r == 0:  # K = -dv at r = R: the horizon's generator, which never leaves it
                return H, 0.0
            st = _fate(k_r >= 0, False, False, u_s - u0, None, None)
            return st, 0.0
        v0 = -k_r / (r * sa)
        st, dphi = orbit_mp(u0, v0 * v0, u_s, k_r >= 0, Rm)
        return st, float(dphi)


def deflection_mp(a, ro, r_sph, observer, rst, R, digits):
    """`ray_mp` over flat arrays (validated by the caller); rst None unless observer = fall."""
    status = np.zeros(a.shape, np.int32)
    dphi = np.zeros(a.shape)
    for i in range(a.size):
        r_start = None if rst is None else float(rst[i])
        status[i], dphi[i] = ray_mp(
            float(a[i]), float(ro[i]), float(r_sph[i]), observer, r_start, float(R), digits
        )
    return status, dphi


def _unit_mp(theta, phi):
    """r-hat, theta-hat, phi-hat at latitude theta, longitude phi (`scene.unit_vectors`)."""
    ct, st, cp, sp = mp.cos(theta), mp.sin(theta), mp.cos(phi), mp.sin(phi)
    return [ct * cp, ct * sp, st], [-st * cp, -st * sp, ct], [-sp, cp, mp.mpf(0)]


def _tetrad_ef_mp(r, u, R, radial):
    """The tetrad's rows (u, e_right, e_up, e_forward) in (v, r, th-hat, ph-hat) components,
    mp numbers (docs/physics.md §2-3: the radial closed form, or the boost of the canonic
    tetrad), from the observer's stored 4-velocity taken exactly."""
    h = (r - R) / r
    z, o = mp.mpf(0), mp.mpf(1)
    e_th, e_ph = [z, z, o, z], [z, z, z, o]

    def inner(a, b):
        return -h * a[0] * b[0] + a[0] * b[1] + a[1] * b[0] + a[2] * b[2] + a[3] * b[3]

    if radial:
        E = h * u[0] - u[1]
        w = 1 / (E - u[1])
        uu, e_out = [w, u[1], z, z], [w, E, z, z]
    else:
        s = mp.sqrt(abs(h))
        O, N = (
            ([1 / s, z, z, z], [1 / s, s, z, z]) if h > 0 else ([1 / s, -s, z, z], [1 / s, z, z, z])
        )
        gamma = -inner(u, O)

        def boost(e):
            c = inner(u, e) / (1 + gamma)
            return [e[i] + c * (u[i] + O[i]) for i in range(4)]

        uu, e_out, e_th, e_ph = list(u), boost(N), boost(e_th), boost(e_ph)
    return [uu, e_ph, e_th, [-x for x in e_out]]


def pixel_mp(r, theta, phi, u, radial, direction, r_sphere, R, digits=DIGITS):
    """(status, dphi, landing (3,) float64) of one pixel's backward ray in mpmath: the observer
    (r, latitude theta, longitude phi, stored 4-velocity u as (v, r, th, ph) components,
    `scene.Observer`) and the unit rest-space direction (right, up, forward), all float inputs
    taken exactly. The backward tangent K = sum d_i e_i - u in (v, r, th-hat, ph-hat)
    components gives E = -h K^v + K^r (its Killing energy p_t), dr/dlambda = K^r and r
    dphi/dlambda = |(K^th, K^ph)|, then the orbit as `ray_mp`; the landing direction is
    cos(dphi) r_hat + sin(dphi) t_hat, t_hat the unit transverse part of K."""
    with mp.workdps(digits):
        r, Rm = mp.mpf(float(r)), mp.mpf(float(R))
        u = [mp.mpf(float(x)) for x in u]
        d = [mp.mpf(float(x)) for x in direction]
        norm = mp.sqrt(sum(x * x for x in d))
        d = [x / norm for x in d]
        rows = _tetrad_ef_mp(r, u, Rm, radial)
        K = [sum(d[i] * rows[i + 1][k] for i in range(3)) - rows[0][k] for k in range(4)]
        h = (r - Rm) / r
        E = -h * K[0] + K[1]
        zero3 = np.zeros(3)
        if r < Rm and E <= 0:
            return O, 0.0, zero3
        u0 = 1 / r
        u_s = mp.mpf(0) if math.isinf(r_sphere) else 1 / mp.mpf(float(r_sphere))
        k_r, k_perp = K[1], mp.sqrt(K[2] ** 2 + K[3] ** 2)
        r_hat, th_hat, ph_hat = _unit_mp(mp.mpf(float(theta)), mp.mpf(float(phi)))
        if k_perp == 0:  # radial: no turning point, dphi = 0
            if k_r == 0:
                return H, 0.0, zero3
            st = _fate(k_r >= 0, False, False, u_s - u0, None, None)
            return st, 0.0, np.array([float(x) for x in r_hat]) if st == S else zero3
        v0 = -u0 * k_r / k_perp
        st, dphi = orbit_mp(u0, v0 * v0, u_s, k_r >= 0, Rm)
        if st != S:
            return st, 0.0, zero3
        t = [(K[2] * th_hat[j] + K[3] * ph_hat[j]) / k_perp for j in range(3)]
        land = [mp.cos(dphi) * r_hat[j] + mp.sin(dphi) * t[j] for j in range(3)]
        return st, float(dphi), np.array([float(x) for x in land])


def pixels_mpmath(scene, index, digits=DIGITS):
    """`pixel_mp` (mpmath, the float inputs taken exactly) for chosen pixels of a scene's frame.

    **Arguments:**

    - `scene`: the `scene.Scene` (camera H x W pixels).
    - `index`: (n,) integer array of flat pixel indices (row-major), each in [0, H W).
    - `digits`: mpmath's working precision in decimal digits (default 40).

    **Returns:**

    A tuple `(status, dphi, landing)`: `status` (n,) int32 `scene.Status` codes, `dphi` (n,)
    float64 (0 off the sphere) and `landing` (n, 3) float64 unit landing directions (0 off the
    sphere).

    **Raises:**

    - `ValueError` unless `index` is a 1-D integer array of pixels in range.
    """
    dirs = np.asarray(sc.pixel_directions(scene.camera, np.float64)).reshape(-1, 3)
    index = np.asarray(index)
    if index.ndim != 1 or not np.issubdtype(index.dtype, np.integer):
        raise ValueError(f"index must be a 1-D integer array of pixels, got {index!r}.")
    if index.size and (index.min() < 0 or index.max() >= dirs.shape[0]):
        raise ValueError(f"pixel indices must lie in [0, {dirs.shape[0]}), got {index[:3]}...")
    o = scene.observer
    u = np.asarray(o.u, np.float64)
    status = np.zeros(index.size, np.int32)
    dphi = np.zeros(index.size)
    landing = np.zeros((index.size, 3))
    for k, i in enumerate(index):
        status[k], dphi[k], landing[k] = pixel_mp(
            float(o.r), float(o.theta), float(o.phi), u, bool(o.radial), dirs[i],
            float(scene.r_sphere), float(scene.R), digits,
        )  # fmt: skip
    return status, dphi, landing


def _orbit_roots_mp(u0, v2, R):
    """(real, inner, roots (x1, x2, x3), signs) of the orbit around the observer, as
    `orbit_mp` forms them."""
    c1 = 3 * R * u0**2 - 2 * u0
    c2 = 3 * R * u0 - 1
    a, b, c, d = R, c2, c1, v2
    disc = 18 * a * b * c * d - 4 * b**3 * d + b**2 * c**2 - 4 * a * c**3 - 27 * a**2 * d**2
    real = disc > 0
    roots = _cubic_roots(a, b, c, d)
    if real:
        x1, x2, x3 = sorted(mp.re(r) for r in roots)
        inner = x3 <= 0
        return real, inner, (x1, x2, x3), ((1, 1, 1) if inner else (1, -1, -1))
    k = min(range(3), key=lambda i: abs(mp.im(roots[i])))
    pair = [roots[i] for i in range(3) if i != k]
    return real, False, (mp.re(roots[k]), pair[0], pair[1]), (1, 1, 1)


def path_mp(u0, v2, u_s, outward, other, R):
    """(status, the ray's monotone segments [(x_from, x_to), ...] in travel order, the roots and
    the factor signs) of the backward ray to the point where its status is decided (the
    sphere, the horizon for HOLE and OTHER_UNIVERSE, u = 0 for ESCAPE), mp numbers."""
    real, inner, rts, signs = _orbit_roots_mp(u0, v2, R)
    x_s = u_s - u0
    x2 = rts[1] if real else None
    x3 = rts[2] if real else None
    st = O if other else _fate(outward, real, inner, x_s, x2, x3)
    x_end = {S: x_s, X: -u0}.get(st, 1 / R - u0)
    zero = mp.mpf(0)
    if not real:
        segs = [(zero, x_end)]
    elif not inner:
        before = outward or (st == S and x_s > 0)
        segs = [(zero, x_end)] if before else [(zero, x2), (x2, x_end)]
    else:
        before = (not outward) or (st == S and x_s < 0) or st == O
        segs = [(zero, x_end)] if before else [(zero, x3), (x3, x_end)]
    return st, segs, rts, signs


def _invert_leg(start, end, target, rts, signs, R):
    """The x in [start, end] (either order) with int_start^x dx / sqrt|Q| = target, by
    bracketed root finding (mpmath's Anderson-Bjorck on the monotone leg, which keeps the
    bracket: the integrand's square-root singularity at a turning point does not stop it)."""
    lo, hi = min(start, end), max(start, end)

    def f(x):
        x = min(max(x, lo), hi)
        return _leg(min(start, x), max(start, x), rts, signs, R) - target

    if target <= 0:
        return start
    tol = mp.mpf(10) ** (-mp.mp.dps + 6) * max(abs(lo), abs(hi), mp.mpf(1))
    return mp.findroot(f, (start, end), solver="anderson", tol=tol**2, verify=False)


def _ray_path_mp(alpha, r_obs, r_sphere, kind, r_start, R):
    """(u0, segments, roots, signs) of `ray_mp`'s backward ray (`path_mp`), mp numbers at the
    caller's precision; None for a radial ray (it sweeps no angle)."""
    a, r, Rm = mp.mpf(alpha), mp.mpf(r_obs), mp.mpf(R)
    u_s = mp.mpf(0) if math.isinf(r_sphere) else 1 / mp.mpf(r_sphere)
    rst = None if r_start is None else mp.mpf(r_start)
    E_o, u_r = observer_mp(kind, r, rst, Rm)
    ca, sa = mp.cos(a), mp.sin(a)
    E = E_o + u_r * ca
    k_r = -(E_o * ca + u_r)
    if sa == 0:
        return None
    u0 = 1 / r
    v0 = -k_r / (r * sa)
    _, segs, rts, signs = path_mp(u0, v0 * v0, u_s, k_r >= 0, r < Rm and E <= 0, Rm)
    return u0, segs, rts, signs


def radius_mp(alpha, phi, r_obs, r_sphere, kind, r_start, R, digits=DIGITS):
    """The radius (a Python float; nan beyond the ray's end, inf at ESCAPE's end) of the
    backward ray of `ray_mp`'s (alpha, r_obs, r_sphere, kind, r_start, R) after sweeping phi
    from the observer: the point where Carlson's swept angle (mpmath.elliprf) equals phi, on
    the leg that holds it (`path_mp`), to `digits` digits; the float inputs taken exactly."""
    with mp.workdps(digits):
        ph = mp.mpf(phi)
        if ph == 0:
            return float(r_obs)
        path = _ray_path_mp(alpha, r_obs, r_sphere, kind, r_start, R)
        if path is None:  # radial: no angle is swept
            return math.nan
        u0, segs, rts, signs = path
        Rm = mp.mpf(R)
        acc = mp.mpf(0)
        for x_from, x_to in segs:
            seg = _leg(min(x_from, x_to), max(x_from, x_to), rts, signs, Rm)
            if ph <= acc + seg:
                x = _invert_leg(x_from, x_to, ph - acc, rts, signs, Rm)
                u = u0 + x
                return float(1 / u) if u > 0 else math.inf
            acc += seg
        return math.nan


def end_angle_mp(alpha, r_obs, r_sphere, kind, r_start, R, digits=DIGITS):
    """The orbital angle (rad, a Python float) `ray_mp`'s backward ray sweeps to its end (the
    point where its status is decided, `path_mp`): `radius_mp` is finite for phi below it and
    nan above; 0 for a radial ray. To `digits` digits, the float inputs taken exactly."""
    with mp.workdps(digits):
        path = _ray_path_mp(alpha, r_obs, r_sphere, kind, r_start, R)
        if path is None:
            return 0.0
        _, segs, rts, signs = path
        Rm = mp.mpf(R)
        return float(mp.fsum(_leg(min(a, b), max(a, b), rts, signs, Rm) for a, b in segs))
