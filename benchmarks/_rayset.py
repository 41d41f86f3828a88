"""Rays across every regime a scene can put an observer in (issue 17's certification, issue
18's conformance set): far observers to 1e7 R, the photon sphere at 1.5 R (1 +- 10^-k) and
exactly, both sides of the horizon to 1e-12, the interior to 1e-3 R, rays grazing the
shadow's edge to 1e-12, rays that start at their turning point, rain and fall observers, and
ordinary rays with spheres inside and outside the observer: every fate. Radial observers
only (canonic, rain, fall), as `reference.deflection` takes them. G = c = 1, R = 1."""

import math

import numpy as np

import scene as sc

BC = 1.5 * math.sqrt(3.0)


def _n(x):
    return max(1, int(round(x)))


def observer_state(kind, r, r_start):
    """(E_o, u_r) of the radial observer (docs/physics.md §2; R = 1), in Python floats."""
    return _STATES[sc.radial_kind(kind)](1 - 1 / r, r, r_start)


# each radial kind's (E_o, u_r) in Python floats (the sets' rays are made from these)
_STATES = {
    sc.CANONIC: lambda h, r, r_start: (math.sqrt(h), 0.0) if h > 0 else (0.0, -math.sqrt(-h)),
    sc.RAIN: lambda h, r, r_start: (1.0, -math.sqrt(1 / r)),
    sc.FALL: lambda h, r, r_start: (
        math.sqrt(1 - 1 / r_start),
        -math.sqrt(max(1 / r - 1 / r_start, 0.0)),
    ),
}


def _bisect(g, lo, hi):
    """A root of g in [lo, hi] (g(lo), g(hi) of opposite signs or zero), to float64's ulp."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if (g(mid) > 0) == (g(lo) > 0):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def critical_alphas(kind, r, r_start):
    """The directions alpha in [0, pi] of the shadow's edge (b = b_c) seen by a radial observer
    at r, from g(alpha) = r sin(alpha) - b_c |E_o + u_r cos(alpha)| = 0 (b = r sin(alpha) / |E|,
    E = E_o + u_r cos(alpha)). Outside the horizon b is largest, r / sqrt(h) >= b_c, at the
    tangent direction cos(alpha_t) = -u_r / E_o (k_r = 0), so there is one edge on each side
    of it, merging into alpha_t at r = 1.5 R (the circular orbit: b = b_c - O(d^2) there);
    inside, the sign changes of g on a grid, refined."""
    E_o, u_r = observer_state(kind, r, r_start)

    def g(a):
        return r * math.sin(a) - BC * abs(E_o + u_r * math.cos(a))

    if r > 1 and abs(u_r) < E_o:
        a_t = math.acos(-u_r / E_o)
        if g(a_t) <= 0:  # r = 1.5 R (to rounding): the edges merge into the tangent
            return [a_t]
        return [_bisect(g, 0.0, a_t), _bisect(g, a_t, math.pi)]
    grid = np.linspace(0.0, math.pi, 2001)
    vals = np.array([g(a) for a in grid])
    idx = np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))
    return [_bisect(g, grid[i], grid[i + 1]) for i in idx]


def rays(rng, n, fraction=1.0):
    """[(regime, observer, r_start, r_obs, r_sphere, alpha array)]: about n rays in all
    (n >= 10^4: n // 10^4 times the base set of ~10,770), or `fraction` of the base set's
    rays per group (at least one) for a smaller set."""
    out = []

    def near(kind, r, r_start, count):
        """count rays 1e-1 ... 1e-12 either side of the shadow's edges, and count/3 anywhere."""
        edges = critical_alphas(kind, r, r_start)
        if not edges and r >= 1:  # outside the horizon an edge always exists
            raise AssertionError(f"no shadow edge for {kind} at r = {r}")
        if not edges:
            return rng.uniform(0, math.pi, count)
        a_c = rng.choice(edges, count)
        off = 10.0 ** -rng.uniform(1, 12, count) * rng.choice([-1, 1], count)
        return np.clip(np.concatenate([a_c + off, rng.uniform(0, math.pi, count // 3)]), 0, math.pi)

    k = max(1, n // 10_000) * fraction
    for r in (1e2, 1e3, 1e4, 1e5, 1e6, 1e7):  # far observers, spheres at infinity and inside
        for r_sph in (math.inf, r / 2):
            out.append(("far", "canonic", None, r, r_sph, near("canonic", r, None, _n(90 * k))))
    ps = [1.5] + [1.5 * (1 + s * 10.0**-j) for j in range(1, 13) for s in (1, -1)]
    for kind, r_start in (("canonic", None), ("rain", None), ("fall", 10.0)):
        for r in ps:  # the photon sphere, exactly and 1e-1 ... 1e-12 either side
            out.append(
                ("photon sphere", kind, r_start, r, 100.0, near(kind, r, r_start, _n(24 * k)))
            )
    hz = [1 + s * 10.0**-j for j in range(1, 13) for s in (1, -1)]
    for kind, r_start, radii in (("canonic", None, hz), ("rain", None, hz + [1.0])):
        for r in radii:  # both sides of the horizon, to 1e-12
            out.append(("horizon", kind, r_start, r, 50.0, near(kind, r, r_start, _n(27 * k))))
    for r in [1 + 10.0**-j for j in range(1, 13)] + [1.0] + [1 - 10.0**-j for j in (1, 6, 12)]:
        out.append(("horizon", "fall", 3.0, r, 50.0, near("fall", r, 3.0, _n(27 * k))))
    for kind, r_start in (("canonic", None), ("rain", None), ("fall", 2.0)):
        for r in (0.9, 0.5, 0.1, 0.01, 1e-3):  # the interior, to 1e-3 R: every fate
            out.append(("interior", kind, r_start, r, 50.0, rng.uniform(0, math.pi, _n(60 * k))))
    for kind in ("canonic", "rain"):
        for r in (2.0, 3.0, 4.0, 6.0, 10.0, 100.0):  # grazing the shadow's edge, to 1e-12
            a_c = np.resize(critical_alphas(kind, r, None), _n(40 * k))
            off = 10.0 ** -np.linspace(3, 12, _n(40 * k)) * np.resize([1, 1, -1, -1], _n(40 * k))
            out.append(("grazing", kind, None, r, 50.0, np.clip(a_c + off, 0, math.pi)))
    for kind, r_start in (("canonic", None), ("rain", None), ("fall", 2e3)):
        for r in (1.2, 2.0, 4.0, 10.0, 1e3):  # rays that start at their turning point (k_r = 0)
            E_o, u_r = observer_state(kind, r, r_start)
            a_t = math.acos(-u_r / E_o)  # k_r = -(E_o cos(alpha) + u_r) = 0
            off = 10.0 ** -np.linspace(2, 15, _n(13 * k)) * np.resize([1, -1], _n(13 * k))
            alpha = np.clip(np.concatenate([[a_t], a_t + off]), 0, math.pi)
            out.append(("turning point", kind, r_start, r, 50.0, alpha))
    for j in range(40):  # ordinary rays anywhere, spheres inside and outside the observer
        r = 10.0 ** rng.uniform(-3, 7)
        r_sph = float(rng.choice([math.inf, 1.0 + 10.0 ** rng.uniform(-2, 7)]))
        if abs(r_sph - r) < 1e-3 * r:
            r_sph = math.inf
        kind = ["canonic", "rain", "fall"][j % 3]
        if sc.radial_kind(kind) is sc.CANONIC and r == 1.0:
            r = 1.01
        r_start = max(2.0 * r, 1.5) if sc.radial_kind(kind).needs_r_start else None
        out.append(("ordinary", kind, r_start, r, r_sph, rng.uniform(0, math.pi, _n(75 * k))))
    return out


# The static observers of the commonest renderer (a camera at rest, the sky at infinity) near
# the hole, and the radii where the shadow's edge is seen (rays-v2's "static, sky at inf").
STATIC_RADII = (1.05, 1.2, 1.5, 2.0, 3.0, 4.0, 6.0, 10.0, 15.0, 20.0, 30.0)
# Observers whose shadow edge is probed ulp by ulp (rays-v2's "edge ulps"): the issue-30 case
# (a canonic observer at 1.2 R, sky at 100 R, alpha the double nearest the critical angle)
# among them.
EDGE_OBSERVERS = (
    ("canonic", None, 1.2), ("canonic", None, 2.0), ("canonic", None, 3.0),
    ("canonic", None, 6.0), ("canonic", None, 30.0), ("canonic", None, 100.0),
    ("rain", None, 2.0), ("rain", None, 6.0), ("fall", 10.0, 3.0), ("fall", 10.0, 6.0),
)  # fmt: skip
EDGE_ULPS = 4


def edge_ulps(alpha_c, n=EDGE_ULPS):
    """alpha_c and the n doubles on each side of it."""
    out, lo, hi = [alpha_c], alpha_c, alpha_c
    for _ in range(n):
        lo, hi = np.nextafter(lo, -1.0), np.nextafter(hi, 4.0)
        out += [lo, hi]
    return np.clip(np.sort(np.array(out)), 0.0, math.pi)


def rays_v2(rng, n, fraction=1.0):
    """`rays` (the same groups from the same generator state, so rays-v1's groups come first)
    followed by two regimes: "static, sky at inf" (canonic observers at STATIC_RADII, r_sphere
    = inf, rays 1e-1 ... 1e-12 either side of the shadow's edge and anywhere) and "edge ulps"
    (for each of EDGE_OBSERVERS, the critical directions and the EDGE_ULPS doubles on each
    side, the sky at 100 R (1000 R beyond 50 R) and at infinity: rays whose fate float64 may
    decide)."""
    out = rays(rng, n, fraction)
    k = max(1, n // 10_000) * fraction

    for r in STATIC_RADII:
        edges = critical_alphas("canonic", r, None)
        count = _n(150 * k)
        a_c = rng.choice(edges, count)
        off = 10.0 ** -rng.uniform(1, 12, count) * rng.choice([-1, 1], count)
        alpha = np.concatenate([a_c + off, rng.uniform(0, math.pi, count // 3 + 1)])
        out.append(("static, sky at inf", "canonic", None, r, math.inf, np.clip(alpha, 0, math.pi)))
    for kind, r_start, r in EDGE_OBSERVERS:
        alpha = np.concatenate([edge_ulps(a) for a in critical_alphas(kind, r, r_start)])
        for r_sph in (100.0 if r < 50.0 else 1e3, math.inf):
            out.append(("edge ulps", kind, r_start, r, r_sph, alpha))
    return out


CROSSING_ORDERS = 3  # k = 0, 1, 2: the direct image, the lensing ring, the photon ring
CROSSING_COLUMNS = ("regime", "kind", "r_start", "r_obs", "r_sphere", "alpha", "phi", "k")


def crossings(rng, n, fraction=1.0) -> dict:
    """The crossing rows of `rays_v2`'s rays (issue 33's crossing set, issue 34's disk
    conformance set): each ray at phi = phi_0 + k pi for k = 0 .. CROSSING_ORDERS - 1, phi_0
    uniform in [0, pi) (the crossings of a plane through the observer at a random
    inclination: the disk's plane meets the ray's orbital plane in a line through the centre,
    crossed every pi of swept angle). Columns CROSSING_COLUMNS as numpy arrays (r_start NaN
    for observers without one), the rows of one ray k-major within its group."""
    groups = rays_v2(rng, n, fraction)
    rows = {c: [] for c in CROSSING_COLUMNS}
    for regime, kind, r_start, r_obs, r_sph, alpha in groups:
        m = alpha.size
        phi0 = rng.uniform(0.0, math.pi, m)
        for k in range(CROSSING_ORDERS):
            for name, v in (("regime", [regime] * m), ("kind", [kind] * m),
                            ("r_start", np.full(m, np.nan if r_start is None else r_start)),
                            ("r_obs", np.full(m, r_obs)), ("r_sphere", np.full(m, r_sph)),
                            ("alpha", alpha), ("phi", phi0 + k * math.pi),
                            ("k", np.full(m, k))):  # fmt: skip
                rows[name].append(np.asarray(v))
    return {c: np.concatenate(v) for c, v in rows.items()}
