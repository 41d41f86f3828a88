"""Instantaneous observers and their tetrads (4-velocity and rest-space basis).

G = c = 1; lengths in units of R. Components are given in ingoing Eddington-Finkelstein
coordinates (v, r) plus orthonormal angular components (theta-hat, phi-hat), which are regular
at r = R; `tetrad` returns Cartesian Kerr-Schild components (t, x, y, z), with t = v - r.
theta is the latitude (thesis Def. 1). Derivations: docs/physics.md §2-§3.
"""

import math

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from ._spacetime import exact_rounding, h

_RADIAL_KINDS = ("canonic", "fall", "rain")
_KINDS = _RADIAL_KINDS + ("orbit", "generic")


def unit_vectors(theta, phi, xp=jnp):
    """Euclidean r-hat, theta-hat (north), phi-hat (east) at latitude theta, longitude phi."""
    ct, st, cp, sp = xp.cos(theta), xp.sin(theta), xp.cos(phi), xp.sin(phi)
    r_hat = xp.stack([ct * cp, ct * sp, st])
    th_hat = xp.stack([-st * cp, -st * sp, ct])
    ph_hat = xp.stack([-sp, cp, xp.zeros_like(sp)])
    return r_hat, th_hat, ph_hat


def ef_inner(a, b, h):
    """<a, b> for vectors given as (v, r, theta-hat, phi-hat) components; ds^2 = -h dv^2 +
    2 dv dr + r^2 dOmega^2, so g_vv = -h, g_vr = 1, g_rr = 0."""
    return -h * a[0] * b[0] + a[0] * b[1] + a[1] * b[0] + a[2] * b[2] + a[3] * b[3]


class Observer(eqx.Module):
    """An instantaneous observer: position and unit future-pointing 4-velocity.

    r, theta (latitude), phi: position. u: 4-velocity as (v, r, theta-hat, phi-hat)
    components. kind: which construction made it (static). Build with `canonic`, `fall`,
    `rain`, `orbit` or `generic`, which validate; the raw constructor validates too.
    """

    r: jnp.ndarray = eqx.field(converter=jnp.asarray)
    theta: jnp.ndarray = eqx.field(converter=jnp.asarray)
    phi: jnp.ndarray = eqx.field(converter=jnp.asarray)
    u: jnp.ndarray = eqx.field(converter=jnp.asarray)
    R: jnp.ndarray = eqx.field(converter=jnp.asarray)
    kind: str = eqx.field(static=True, default="generic")

    def __check_init__(self):
        r, R = float(self.r), float(self.R)
        th, ph = float(self.theta), float(self.phi)
        u = np.asarray(self.u, dtype=np.float64)
        if self.kind not in _KINDS:
            raise ValueError(f"observer.kind must be one of {_KINDS}, got {self.kind!r}.")
        if not (math.isfinite(r) and r > 0):
            raise ValueError(
                f"observer.r must be finite and > 0, got r={r!r} (r = 0 is the "
                "singularity, where nothing can be rendered)."
            )
        # the pole itself, pi/2 in the array's dtype (float32 rounds it up by 4e-8)
        pole = float(np.asarray(math.pi / 2, np.asarray(self.theta).dtype))
        if not (math.isfinite(th) and -pole <= th <= pole):
            raise ValueError(
                f"observer.theta is a latitude and must lie in [-pi/2, pi/2], got theta={th!r}."
            )
        if not math.isfinite(ph):
            raise ValueError(f"observer.phi must be finite, got phi={ph!r}.")
        if u.shape != (4,) or not np.all(np.isfinite(u)):
            raise ValueError(f"observer.u must be 4 finite components (v, r, th, ph), got {u!r}.")
        hr = h(r, R)
        norm = -hr * u[0] ** 2 + 2 * u[0] * u[1] + u[2] ** 2 + u[3] ** 2
        scale = max(1.0, float(np.max(np.abs(u))) ** 2)
        # The norm is a sum of terms of size |u|^2; 1e-9 of that is far above float64
        # rounding (1e-16) and far below any physically different state. Without x64 the
        # components are stored in float32, whose rounding (6e-8) sets the bound instead.
        tol = max(1e-9, 50 * float(np.finfo(np.asarray(self.u).dtype).eps))
        if abs(norm + 1.0) > tol * scale:
            raise ValueError(
                f"observer 4-velocity must be unit timelike (<u,u> = -1), got "
                f"<u,u> = {norm!r} for u = {u.tolist()} at r = {r}."
            )
        # Future-pointing: <u, T> < 0 with T the rain observer, future timelike for all r > 0.
        a = math.sqrt(R / r)
        rain = np.array([1.0 / (1.0 + a), -a, 0.0, 0.0])
        if not ef_inner(u, rain, hr) < 0:
            raise ValueError(
                f"observer 4-velocity must be future-pointing, got u = "
                f"{u.tolist()} at r = {r} (<u, u_rain> must be < 0)."
            )
        if self.kind == "canonic" and r == R:
            raise ValueError(
                f"Canonic observer exactly on the horizon (r = R = {R}) is "
                "undefined because h(R) = 0. Use r = R*(1 + 1e-6) or "
                "R*(1 - 1e-6), or a falling observer, which is regular there."
            )
        if not self.radial and r == R:
            raise ValueError(
                f"An observer with angular motion exactly on the horizon (r = R "
                f"= {R}) has no tetrad in the thesis's construction (a boost from "
                "the canonic observer, undefined at r = R). Move it off r = R."
            )

    @property
    def radial(self) -> bool:
        """True when the observer has no angular velocity (closed-form, horizon-regular tetrad)."""
        if self.kind in RADIAL_KINDS:
            return True
        u = np.asarray(self.u)
        return bool(u[2] == 0 and u[3] == 0)

    @property
    def energy(self):
        """Killing energy per unit mass E = -u_v = h u^v - u^r."""
        return h(self.r, self.R) * self.u[0] - self.u[1]

    def position(self):
        """Cartesian position r * r-hat (Kerr-Schild x, y, z)."""
        r_hat, _, _ = unit_vectors(self.theta, self.phi)
        return self.r * r_hat


def _check_R(R):
    R = float(R)
    if not (math.isfinite(R) and R > 0):
        raise ValueError(f"R must be finite and > 0, got R={R!r}.")
    return R


class RadialKind:
    """A radial observer's construction (issue 32: the kinds as types inside the library; the
    names "canonic", "rain", "fall" stay at the public API and in scene files, resolved once
    by `radial_kind`). `energy_and_velocity(r, r_start, R, xp, hr)`: its Killing energy E and
    u_r = dr/dtau at radii r (docs/physics.md §2); `observer(r, r_start, R)`: the `Observer`
    at (r, 0, 0); `needs_r_start`: whether it falls from rest at r_start."""

    name = "?"
    needs_r_start = False

    def energy_and_velocity(self, r, r_start, R, xp, hr):
        raise NotImplementedError

    def observer(self, r, r_start=None, *, R=1.0) -> "Observer":
        raise NotImplementedError

    def __repr__(self):
        return f"RadialKind({self.name!r})"


class _Canonic(RadialKind):
    """Thesis Def. 10: at rest outside, E = sqrt(h); E = 0 and dr/dtau = -sqrt(-h) inside."""

    name = "canonic"

    def energy_and_velocity(self, r, r_start, R, xp, hr):
        E = xp.where(hr > 0, xp.sqrt(xp.abs(hr)), 0.0)
        u_r = xp.where(hr > 0, 0.0, -xp.sqrt(xp.abs(hr)))
        return E, u_r

    def observer(self, r, r_start=None, *, R=1.0):
        return canonic(r, R=R)


class _Rain(RadialKind):
    """From rest at infinity: E = 1, dr/dtau = -sqrt(R/r)."""

    name = "rain"

    def energy_and_velocity(self, r, r_start, R, xp, hr):
        return xp.ones_like(r), -xp.sqrt(R / r)

    def observer(self, r, r_start=None, *, R=1.0):
        return rain(r, R=R)


class _Fall(RadialKind):
    """From rest at r_start: E = sqrt(h(r_start)), dr/dtau = -sqrt(R/r - R/r_start), written
    without cancellation."""

    name = "fall"
    needs_r_start = True

    def energy_and_velocity(self, r, r_start, R, xp, hr):
        E = xp.sqrt(h(xp.asarray(r_start, np.float64), R))
        u_r = -xp.sqrt(xp.maximum(R / r - R / r_start, 0.0))
        return E, u_r

    def observer(self, r, r_start=None, *, R=1.0):
        if r_start is None or not math.isfinite(float(r_start)):
            raise ValueError("observer='fall' needs r_start (the radius of rest).")
        return fall(r, r_start, R=R)


CANONIC, RAIN, FALL = _Canonic(), _Rain(), _Fall()
RADIAL_KINDS = {k.name: k for k in (CANONIC, FALL, RAIN)}  # name -> kind, the API's order


def radial_kind(kind) -> RadialKind:
    """The radial kind a name ("canonic", "fall", "rain") stands for (a RadialKind is
    returned as it is); ValueError naming the names otherwise."""
    if isinstance(kind, RadialKind):
        return kind
    if isinstance(kind, str) and kind in RADIAL_KINDS:
        return RADIAL_KINDS[kind]
    raise ValueError(f"observer must be one of {_RADIAL_KINDS}, got {kind!r}.")


def radial_velocity(kind, r, r_start=None, *, R=1.0, xp=np, hr=None) -> np.ndarray:
    """4-velocities (..., 4), (v, r, theta-hat, phi-hat) components, of the radial observers
    of a kind (a name or a `RadialKind`: "canonic", "rain", "fall" from rest at r_start) at
    radii r (numpy float64, broadcasting; validated by the caller). With energy E and u_r =
    dr/dtau, u^v = (E + u^r)/h is rewritten as 1/(E - u^r), regular at h = 0 (docs/physics.md
    §2). xp: numpy, or jax.numpy to trace it; hr: h(r) as the caller has it
    (`reference.uncertainty` perturbs it), by default `h`."""
    k = radial_kind(kind)
    r = xp.asarray(r, np.float64)
    hr = h(r, R) if hr is None else hr
    E, u_r = k.energy_and_velocity(r, r_start, R, xp, hr)
    w = 1.0 / (E - u_r)
    zero = xp.zeros_like(w)
    return xp.stack(xp.broadcast_arrays(w, u_r, zero, zero), axis=-1)


def canonic(r, theta=0.0, phi=0.0, *, R=1.0) -> Observer:
    """Thesis Def. 10: static e_t/sqrt(h) outside, -e_r sqrt(-h) inside; undefined at r = R."""
    R = _check_R(R)
    r = float(r)
    if not (math.isfinite(r) and r > 0):
        raise ValueError(f"observer.r must be finite and > 0, got r={r!r}.")
    if r == R:
        raise ValueError(
            f"Canonic observer exactly on the horizon (r = R = {R}) is undefined "
            "because h(R) = 0. Use r = R*(1 + 1e-6) or R*(1 - 1e-6), or a falling "
            "observer, which is regular there."
        )
    u = radial_velocity(CANONIC, r, R=R).tolist()
    return Observer(r, theta, phi, u, R, kind="canonic")


def fall(r, r_start, theta=0.0, phi=0.0, *, R=1.0) -> Observer:
    """Radial free fall from rest at r_start (thesis §6.2): E = sqrt(h(r_start)), falling in."""
    R = _check_R(R)
    r, r_start = float(r), float(r_start)
    if not (math.isfinite(r_start) and r_start > R):
        raise ValueError(
            f"observer.r_start must be finite and > R = {R} (free fall from rest "
            f"starts outside the horizon), got r_start={r_start!r}."
        )
    if not (math.isfinite(r) and 0 < r <= r_start):
        raise ValueError(
            f"observer.r must lie in (0, r_start] for free fall from rest at "
            f"r_start={r_start}, got r={r!r} (the observer falls inward)."
        )
    u = radial_velocity(FALL, r, r_start, R=R).tolist()
    return Observer(r, theta, phi, u, R, kind="fall")


def rain(r, theta=0.0, phi=0.0, *, R=1.0) -> Observer:
    """Radial free fall from rest at infinity: E = 1, dr/dtau = -sqrt(R/r)."""
    R = _check_R(R)
    r = float(r)
    if not (math.isfinite(r) and r > 0):
        raise ValueError(f"observer.r must be finite and > 0, got r={r!r}.")
    return Observer(r, theta, phi, radial_velocity(RAIN, r, R=R).tolist(), R, kind="rain")


def radial_observer(kind, r, r_start=None, *, R=1.0) -> Observer:
    """A radial observer by name (or `RadialKind`) at (r, theta = 0, phi = 0): "canonic",
    "rain" or "fall" (from rest at r_start) -- the observers of the per-ray deflection APIs."""
    return radial_kind(kind).observer(r, r_start, R=R)


def orbit_position(psi, zeta):
    """Unit position and unit direction of motion at orbital angle psi in the plane through
    the x axis inclined by zeta to the equator (thesis §5.3: node at phi = 0)."""
    pos = np.array([math.cos(psi), math.sin(psi) * math.cos(zeta), math.sin(psi) * math.sin(zeta)])
    vel = np.array([-math.sin(psi), math.cos(psi) * math.cos(zeta), math.cos(psi) * math.sin(zeta)])
    return pos, vel


def orbit(r, psi, zeta, r_turn, L, *, outgoing=False, R=1.0) -> Observer:
    """Geodesic observer with specific angular momentum L in the orbit plane of inclination zeta
    (thesis §5.3, §6.4), at radius r and orbital angle psi, with r' = 0 at r_turn (so that
    E^2 = h(r_turn)(1 + L^2/r_turn^2)). outgoing selects the sign of dr/dtau."""
    R = _check_R(R)
    r, psi, zeta, r_turn, L = map(float, (r, psi, zeta, r_turn, L))
    for name, val in (("r", r), ("psi", psi), ("zeta", zeta), ("r_turn", r_turn), ("L", L)):
        if not math.isfinite(val):
            raise ValueError(f"observer.{name} must be finite, got {val!r}.")
    if not r_turn > R:
        raise ValueError(
            f"observer.r_turn must be > R = {R} (the orbit starts at rest in r "
            f"outside the horizon, thesis §6.4), got r_turn={r_turn}."
        )
    if not r > 0:
        raise ValueError(f"observer.r must be > 0, got r={r}.")
    E2 = h(r_turn, R) * (1.0 + L * L / (r_turn * r_turn))
    V = h(r, R) * (1.0 + L * L / (r * r))
    if E2 - V < -1e-12 * max(1.0, E2):
        raise ValueError(
            f"observer at r={r} is not reachable on the orbit with r_turn={r_turn}, "
            f"L={L}: E^2 = {E2} < V_eff(r) = {V} (the rule is E^2 >= h(r)(1+L^2/r^2))."
        )
    if r < R and outgoing:
        raise ValueError(
            f"observer.outgoing=True at r={r} < R: inside the horizon every "
            "observer moves to smaller r."
        )
    u_r = math.sqrt(max(E2 - V, 0.0)) * (1.0 if outgoing else -1.0)
    return orbit_state(r, psi, zeta, u_r, L, R=R)


def orbit_state(r, psi, zeta, u_r, L, *, R=1.0) -> Observer:
    """The geodesic observer at radius r and orbital angle psi of the plane through the x axis
    inclined by zeta, with dr/dtau = u_r and specific angular momentum L; its energy follows
    from the state, E^2 = u_r^2 + h (1 + L^2/r^2), so any state of an orbit integrator
    (thesis §6.4) gives a unit, future-pointing 4-velocity."""
    R = _check_R(R)
    r, psi, zeta, u_r, L = map(float, (r, psi, zeta, u_r, L))
    for name, val in (("r", r), ("psi", psi), ("zeta", zeta), ("u_r", u_r), ("L", L)):
        if not math.isfinite(val):
            raise ValueError(f"observer.{name} must be finite, got {val!r}.")
    if not r > 0:
        raise ValueError(f"observer.r must be > 0, got r={r}.")
    hr = h(r, R)
    E2 = u_r * u_r + hr * (1.0 + L * L / (r * r))
    if r < R and u_r >= 0 or E2 < 0:
        raise ValueError(
            f"observer at r={r} < R with u_r={u_r}: inside the horizon every observer moves "
            "to smaller r (u_r < 0) with u_r^2 >= -h (1 + L^2/r^2)."
        )
    E = math.sqrt(E2)
    pos, vel = orbit_position(psi, zeta)
    theta = math.asin(max(-1.0, min(1.0, pos[2])))
    phi = math.atan2(pos[1], pos[0])
    _, th_hat, ph_hat = unit_vectors(theta, phi, xp=np)
    u_tan = L / r
    # u^v from E = h u^v - u^r; for u^r < 0 use the form regular at h = 0.
    if u_r < 0 or hr == 0:
        u_v = (1.0 + L * L / (r * r)) / (E - u_r)
    else:
        u_v = (E + u_r) / hr
    u = [u_v, u_r, u_tan * float(vel @ th_hat), u_tan * float(vel @ ph_hat)]
    return Observer(r, theta, phi, u, R, kind="orbit")


def generic(r, theta, phi, u, *, R=1.0) -> Observer:
    """Any observer from its 4-velocity components (v, r, theta-hat, phi-hat)."""
    return Observer(
        float(r), float(theta), float(phi), [float(x) for x in u], _check_R(R), kind="generic"
    )


def _ef_to_ks(a, r_hat, th_hat, ph_hat):
    """(v, r, th-hat, ph-hat) components -> Cartesian Kerr-Schild (t, x, y, z); t = v - r."""
    spatial = a[1] * r_hat + a[2] * th_hat + a[3] * ph_hat
    return jnp.concatenate([jnp.reshape(a[0] - a[1], (1,)), spatial])


def radial_vectors(E, u_r):
    """4-velocity and outward unit vector, (v, r, th, ph) components, of a radial observer with
    Killing energy E and dr/dtau = u_r: u = (w, u_r), e_out = (w, E), w = 1/(E - u_r). The
    form (E + u_r)/h of u^v is rewritten so that nothing divides by h (docs/physics.md §2)."""
    w = 1.0 / (E - u_r)
    zero = jnp.zeros_like(w)
    return jnp.stack([w, u_r, zero, zero]), jnp.stack([w, E, zero, zero])


def canonic_vectors(hr):
    """The canonic observer's 4-velocity O and outward unit vector N (thesis Def. 10), (v, r,
    th, ph) components, at h = hr != 0: outside O = e_t/sqrt(h) = (1/s, 0), N = (1/s, s);
    inside O = -e_r sqrt(-h) = (1/s, -s), N = (1/s, 0), s = sqrt|h| (traceable)."""
    s = jnp.sqrt(jnp.abs(hr))
    zero = jnp.zeros_like(s)
    outside = hr > 0
    O = jnp.where(outside, jnp.stack([1 / s, zero, zero, zero]), jnp.stack([1 / s, -s, zero, zero]))
    N = jnp.where(outside, jnp.stack([1 / s, s, zero, zero]), jnp.stack([1 / s, zero, zero, zero]))
    return O, N


def tetrad(observer: Observer, radial: bool | None = None):
    """The observer's tetrad: its 4-velocity and the standard rest-space basis (thesis Remark
    3), in Kerr-Schild Cartesian contravariant components: rows (u, e_right, e_up, e_forward),
    shape (4, 4).

    At zero yaw/pitch/roll, forward is the direction of the centre (Def. 13) and up the
    projection of +theta-hat. Radial observers (canonic, fall, rain) use the closed form,
    regular at r = R; others the pure boost of the canonic tetrad (thesis §5.3), which is what
    the thesis's rotation-aberration-rotation pipeline implements for radial and circular
    motion (its alpha of (5.3.6) turns the camera otherwise: docs/physics.md §15,
    `fastpath.thesis_frame`)."""
    if radial is None:
        radial = observer.radial
    return tetrad_at(observer.r, observer.theta, observer.phi, observer.u, observer.R, radial)


def tetrad_at(r, theta, phi, u, R, radial: bool, hr=None, rounding=None):
    """`tetrad` from raw arrays (traceable, vmappable); radial is static. hr: h(r) as the
    caller has it, by default `h`; rounding: a hook at each rounding site (`exact_rounding`;
    `reference.uncertainty` perturbs hr and the sites)."""
    rows, _, hats = _ef_tetrad(r, theta, phi, u, R, radial, hr, rounding)
    ks = [_ef_to_ks(v, *hats) for v in rows]
    if rounding is not None:
        # t = a^v - a^r (1/2 on |a^v| + |a^r|); spatial: up to three products with the unit
        # vectors, each entry of which is a product of trigonometric values good to 1 ulp
        # (2.5), summed (1.5): 4 on the terms' magnitudes (an exact 0 stays 0), or exact when
        # the unit vectors are the coordinate axes (theta = phi = 0: one term per entry, x 1).
        axes = jnp.all(jnp.isin(jnp.stack(hats), jnp.array([-1.0, 0.0, 1.0])))
        c = jnp.concatenate([jnp.array([0.5]), jnp.where(axes, 0.0, 4.0) * jnp.ones(3)])
        ks = [
            rounding(f"ks{k}", v, c, lambda e=e: _ef_to_ks_magnitude(e, *hats))  # fmt: skip
            for k, (v, e) in enumerate(zip(ks, rows, strict=True))
        ]
    return jnp.stack(ks)


def _ef_to_ks_magnitude(a, r_hat, th_hat, ph_hat):
    """The magnitudes the rounding of `_ef_to_ks` scales with, per component."""
    b = jnp.abs
    spatial = b(a[1]) * b(r_hat) + b(a[2]) * b(th_hat) + b(a[3]) * b(ph_hat)
    return jnp.concatenate([jnp.reshape(b(a[0]) + b(a[1]), (1,)), spatial])


def tetrad_energies(observer: Observer, radial: bool | None = None):
    """The Killing energies -g(d/dt, e) of the rows e of `tetrad` (u, e_right, e_up,
    e_forward), shape (4,), in closed form: a photon's E = p_t with backward tangent K = sum
    d_i e_i - u is then E(u) - sum d_i E(e_i), with no cancellation of Kerr-Schild components
    (which from an observer falling at r = 1e-3 R costs 5e6 eps in p_t; docs/physics.md §13).
    Radial observers: E(u) = E, E(e_forward) = -E(e_out) = -u^r, 0 across; boosted ones:
    linear in the boost, from E(O) and E(N) of the canonic vectors."""
    if radial is None:
        radial = observer.radial
    o = observer
    return tetrad_energies_at(o.r, o.theta, o.phi, o.u, o.R, radial)


def tetrad_energies_at(r, theta, phi, u, R, radial: bool, hr=None, rounding=None):
    """`tetrad_energies` from raw arrays (traceable, vmappable), as `tetrad_at`."""
    _, energies, _ = _ef_tetrad(r, theta, phi, u, R, radial, hr, rounding)
    return jnp.stack(energies)


def _ef_tetrad(r, theta, phi, u, R, radial, hr, rounding):
    """The tetrad's rows in (v, r, th-hat, ph-hat) components, their Killing energies
    -g(d/dv, a) = h a^v - a^r in closed form, and the unit vectors. Rounding sites (c in eps,
    on the magnitude given): E = h u^v - u^r (1: two roundings of eps/2), w = 1/(E - u^r)
    (1, a sum of non-negative terms and a division); boosted: gamma = -<u, O> (2.5: five
    terms), each row's coefficient <u, e>/(1 + gamma) (3.5) and the row and energy it forms
    (1)."""
    rnd = exact_rounding if rounding is None else rounding
    a = jnp.abs
    hr = h(r, R) if hr is None else hr
    r_hat, th_hat, ph_hat = unit_vectors(theta, phi)
    zero = jnp.zeros_like(r)
    one = jnp.ones_like(r)
    e_th = jnp.stack([zero, zero, one, zero])
    e_ph = jnp.stack([zero, zero, zero, one])
    if radial:
        E = rnd("E_obs", hr * u[0] - u[1], 1.0, lambda: a(hr * u[0]) + a(u[1]))
        uu, e_out = radial_vectors(E, u[1])
        if rounding is not None:  # w = 1/(E - u^r), shared by both rows
            w = rnd("w", uu[0], 1.0, lambda: a(uu[0]))
            uu, e_out = uu.at[0].set(w), e_out.at[0].set(w)
        # h w - u_r = E and, with h w = E + u_r (normalisation), h w - E = u_r.
        en_u, en_out, en_th, en_ph = E, u[1], zero, zero
    else:
        O, N = canonic_vectors(hr)

        def inner_terms(x, y):  # |terms| of ef_inner(x, y)
            return (a(hr * x[0] * y[0]) + a(x[0] * y[1]) + a(x[1] * y[0]) + a(x[2] * y[2])
                    + a(x[3] * y[3]))  # fmt: skip

        gamma = rnd("gamma", -ef_inner(u, O, hr), 2.5, lambda: inner_terms(u, O))
        s = jnp.sqrt(jnp.abs(hr))
        outside = hr > 0
        en_O, en_N = jnp.where(outside, s, zero), jnp.where(outside, zero, -s)
        en_u = rnd("E_obs", hr * u[0] - u[1], 1.0, lambda: a(hr * u[0]) + a(u[1]))

        def boost(k, e, en_e):
            c = ef_inner(u, e, hr) / (1.0 + gamma)
            c = rnd(f"coef{k}", c, 3.5, lambda: inner_terms(u, e) / a(1.0 + gamma))
            row = rnd(f"row{k}", e + c * (u + O), 1.0, lambda: a(e) + a(c) * (a(u) + a(O)))
            en = rnd(f"en{k}", en_e + c * (en_u + en_O), 1.0,
                     lambda: a(en_e) + a(c) * (a(en_u) + a(en_O)))  # fmt: skip
            return row, en

        (e_out, en_out), (e_th, en_th), (e_ph, en_ph) = (
            boost(0, N, en_N), boost(1, e_th, zero), boost(2, e_ph, zero)
        )  # fmt: skip
        uu = u
    rows = (uu, e_ph, e_th, -e_out)
    energies = (en_u, en_ph, en_th, -en_out)
    return rows, energies, (r_hat, th_hat, ph_hat)
