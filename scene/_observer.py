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

from ._spacetime import h

_RADIAL_KINDS = ("canonic", "fall", "rain")
_KINDS = _RADIAL_KINDS + ("orbit", "generic")


def unit_vectors(theta, phi, xp=jnp):
    """Euclidean r-hat, theta-hat (north), phi-hat (east) at latitude theta, longitude phi.

    **Arguments:**

    - `theta`: the latitude (rad); scalar or array.
    - `phi`: the longitude (rad); of theta's shape (the components are stacked, not
      broadcast).
    - `xp`: the array module, jax.numpy (default) or numpy.

    **Returns:**

    `(r_hat, th_hat, ph_hat)`: each of shape (3, *theta.shape), the Cartesian (x, y, z)
    components on the first axis.
    """
    ct, st, cp, sp = xp.cos(theta), xp.sin(theta), xp.cos(phi), xp.sin(phi)
    r_hat = xp.stack([ct * cp, ct * sp, st])
    th_hat = xp.stack([-st * cp, -st * sp, ct])
    ph_hat = xp.stack([-sp, cp, xp.zeros_like(sp)])
    return r_hat, th_hat, ph_hat


def ef_inner(a, b, h):
    """<a, b> for vectors given as (v, r, theta-hat, phi-hat) components.

    ds^2 = -h dv^2 + 2 dv dr + r^2 dOmega^2, so g_vv = -h, g_vr = 1, g_rr = 0.

    **Arguments:**

    - `a`, `b`: the vectors, components on the first axis: (4,) or (4, ...) arrays.
    - `h`: h(r) at their point, broadcasting with a component.

    **Returns:**

    The inner product, of the components' broadcast shape.
    """
    return -h * a[0] * b[0] + a[0] * b[1] + a[1] * b[0] + a[2] * b[2] + a[3] * b[3]


class Observer(eqx.Module):
    """An instantaneous observer: position and unit future-pointing 4-velocity.

    Build with `canonic`, `fall`, `rain`, `orbit` or `generic`, which validate; the raw
    constructor validates too.

    **Fields:**

    - `r`: the radius (units of R), finite and > 0; scalar array.
    - `theta`: the latitude (rad), in [-pi/2, pi/2]; scalar array.
    - `phi`: the longitude (rad), finite; scalar array.
    - `u`: the 4-velocity as (v, r, theta-hat, phi-hat) components, a (4,) array: finite,
      unit timelike (<u, u> = -1 to max(1e-9, 50 eps of its dtype) times max(1, max |u_i|^2))
      and future-pointing (<u, u_rain> < 0).
    - `R`: the Schwarzschild radius; scalar array.
    - `kind`: which construction made it (static): "canonic", "fall", "rain", "orbit" or
      "generic" (the default).

    **Raises:**

    ValueError naming the rule when a field breaks one above, and for a canonic observer, or
    one with angular motion, exactly at r = R (h(R) = 0: no tetrad there).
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
        if self.kind in _RADIAL_KINDS:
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


def orbit_position(psi, zeta):
    """Unit position and unit direction of motion at orbital angle psi in the plane through
    the x axis inclined by zeta to the equator (thesis §5.3: node at phi = 0)."""
    pos = np.array([math.cos(psi), math.sin(psi) * math.cos(zeta), math.sin(psi) * math.sin(zeta)])
    vel = np.array([-math.sin(psi), math.cos(psi) * math.cos(zeta), math.cos(psi) * math.sin(zeta)])
    return pos, vel


def orbit(r, psi, zeta, r_turn, L, *, outgoing=False, R=1.0) -> Observer:
    """Geodesic observer with specific angular momentum L in the orbit plane of inclination zeta.

    Thesis §5.3, §6.4: at radius r and orbital angle psi, with r' = 0 at r_turn (so that
    E^2 = h(r_turn)(1 + L^2/r_turn^2)). The plane passes through the x axis (node at
    phi = 0); the state is built by `orbit_state`.

    **Arguments:**

    - `r`: the radius, > 0.
    - `psi`: the orbital angle (rad).
    - `zeta`: the plane's inclination to the equator (rad).
    - `r_turn`: the radius where r' = 0, > R (the orbit starts at rest in r outside the
      horizon).
    - `L`: the specific angular momentum.
    - `outgoing`: selects the sign of dr/dtau (True: outward; not allowed at r < R);
      keyword-only (default False).
    - `R`: the Schwarzschild radius, finite and > 0; keyword-only (default 1).

    All finite numbers; r must be reachable, E^2 >= h(r)(1 + L^2/r^2) (to 1e-12 max(1, E^2)).

    **Returns:**

    The `Observer`, kind "orbit".

    **Raises:**

    ValueError when a rule above is broken.
    """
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
    """The geodesic observer at a state (r, psi, u_r, L) of the plane inclined by zeta.

    At radius r and orbital angle psi of the plane through the x axis inclined by zeta, with
    dr/dtau = u_r and specific angular momentum L; its energy follows from the state,
    E^2 = u_r^2 + h (1 + L^2/r^2), so any state of an orbit integrator (thesis §6.4) gives a
    unit, future-pointing 4-velocity.

    **Arguments:**

    - `r`: the radius, > 0.
    - `psi`: the orbital angle (rad).
    - `zeta`: the plane's inclination to the equator (rad).
    - `u_r`: dr/dtau; < 0 inside the horizon, with u_r^2 >= -h (1 + L^2/r^2).
    - `L`: the specific angular momentum.
    - `R`: the Schwarzschild radius, finite and > 0; keyword-only (default 1).

    All finite numbers.

    **Returns:**

    The `Observer`, kind "orbit".

    **Raises:**

    ValueError when a rule above is broken.
    """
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
    """Any observer from its 4-velocity components (v, r, theta-hat, phi-hat).

    **Arguments:**

    - `r`: the radius.
    - `theta`: the latitude (rad).
    - `phi`: the longitude (rad).
    - `u`: the 4-velocity, 4 numbers (v, r, theta-hat, phi-hat).
    - `R`: the Schwarzschild radius, finite and > 0; keyword-only (default 1).

    **Returns:**

    The `Observer`, kind "generic".

    **Raises:**

    ValueError on a bad R or a broken `Observer` rule (u unit timelike, future-pointing, ...).
    """
    return Observer(
        float(r), float(theta), float(phi), [float(x) for x in u], _check_R(R), kind="generic"
    )
