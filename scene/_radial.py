"""The radial observers (canonic, rain, fall) as types (issue 32): `RadialKind` and its three
instances, resolved once from their public names (`radial_kind`), their 4-velocities
(`radial_velocity`) and their constructors. G = c = 1; lengths in units of R; components
(v, r, theta-hat, phi-hat) as `scene._observer`'s. Derivations: docs/physics.md §2."""

import math

import numpy as np

from ._observer import _RADIAL_KINDS, Observer, _check_R
from ._spacetime import h


class RadialKind:
    """A radial observer's construction.

    Issue 32: the kinds as types inside the library; the names "canonic", "rain", "fall" stay
    at the public API and in scene files, resolved once by `radial_kind`. The instances are
    `CANONIC`, `RAIN` and `FALL` (`RADIAL_KINDS`: name -> kind).
    `energy_and_velocity(r, r_start, R, xp, hr)`: its Killing energy E and u_r = dr/dtau at
    radii r (docs/physics.md §2); `observer(r, r_start, R)`: the `Observer` at (r, 0, 0).

    **Fields:**

    - `name`: the kind's name, "canonic", "rain" or "fall" (class attribute).
    - `needs_r_start`: whether it falls from rest at r_start (class attribute; default False).
    """

    name = "?"
    needs_r_start = False

    def energy_and_velocity(self, r, r_start, R, xp, hr):
        """The kind's Killing energy E and u_r = dr/dtau at radii r (docs/physics.md §2).

        Each kind implements it (the base class raises NotImplementedError).

        **Arguments:**

        - `r`: the radii; float64 array of any shape.
        - `r_start`: the radius of rest (read by the kinds that `needs_r_start`).
        - `R`: the Schwarzschild radius.
        - `xp`: the array module, numpy or jax.numpy.
        - `hr`: h(r) as the caller has it, of r's shape.

        **Returns:**

        `(E, u_r)`: arrays that broadcast to r's shape.
        """
        raise NotImplementedError

    def observer(self, r, r_start=None, *, R=1.0) -> "Observer":
        """The `Observer` of this kind at (r, theta = 0, phi = 0).

        Each kind implements it (the base class raises NotImplementedError).

        **Arguments:**

        - `r`: the radius (a number).
        - `r_start`: the radius of rest (required by "fall"; default None).
        - `R`: the Schwarzschild radius, keyword-only (default 1).

        **Returns:**

        The `Observer`.

        **Raises:**

        ValueError as the kind's constructor (`canonic`, `rain`, `fall`); "fall" also when
        r_start is None or not finite.
        """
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
# the Observer's own list of radial kinds (scene._observer, which cannot import this module)
assert tuple(RADIAL_KINDS) == _RADIAL_KINDS, (tuple(RADIAL_KINDS), _RADIAL_KINDS)


def radial_kind(kind) -> RadialKind:
    """The radial kind a name ("canonic", "fall", "rain") stands for.

    **Arguments:**

    - `kind`: a name, or a `RadialKind` (returned as it is).

    **Returns:**

    The `RadialKind`.

    **Raises:**

    ValueError naming the names when kind is neither.
    """
    if isinstance(kind, RadialKind):
        return kind
    if isinstance(kind, str) and kind in RADIAL_KINDS:
        return RADIAL_KINDS[kind]
    raise ValueError(f"observer must be one of {tuple(RADIAL_KINDS)}, got {kind!r}.")


def radial_velocity(kind, r, r_start=None, *, R=1.0, xp=np, hr=None) -> np.ndarray:
    """4-velocities of the radial observers of a kind at radii r.

    With energy E and u_r = dr/dtau, u^v = (E + u^r)/h is rewritten as 1/(E - u^r), regular at
    h = 0 (docs/physics.md §2).

    **Arguments:**

    - `kind`: a name or a `RadialKind`: "canonic", "rain", "fall" (from rest at r_start).
    - `r`: the radii; array of any shape, converted to float64 (validated by the caller).
    - `r_start`: the radius of rest, for "fall" (default None).
    - `R`: the Schwarzschild radius, keyword-only (default 1).
    - `xp`: numpy (default), or jax.numpy to trace it; keyword-only.
    - `hr`: h(r) as the caller has it (`reference.uncertainty` perturbs it); by default
      (None) `h`. Keyword-only.

    **Returns:**

    A (..., 4) float64 array of (v, r, theta-hat, phi-hat) components, ... the broadcast shape
    of r (with r_start and hr).

    **Raises:**

    ValueError for an unknown kind (`radial_kind`).
    """
    k = radial_kind(kind)
    r = xp.asarray(r, np.float64)
    hr = h(r, R) if hr is None else hr
    E, u_r = k.energy_and_velocity(r, r_start, R, xp, hr)
    w = 1.0 / (E - u_r)
    zero = xp.zeros_like(w)
    return xp.stack(xp.broadcast_arrays(w, u_r, zero, zero), axis=-1)


def canonic(r, theta=0.0, phi=0.0, *, R=1.0) -> Observer:
    """The canonic observer (thesis Def. 10): static e_t/sqrt(h) outside, -e_r sqrt(-h) inside.

    Undefined at r = R.

    **Arguments:**

    - `r`: the radius, finite, > 0 and != R (a number).
    - `theta`: the latitude (rad), in [-pi/2, pi/2] (default 0).
    - `phi`: the longitude (rad), finite (default 0).
    - `R`: the Schwarzschild radius, finite and > 0; keyword-only (default 1).

    **Returns:**

    The `Observer`, kind "canonic".

    **Raises:**

    ValueError when a rule above is broken (r = R exactly included).
    """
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
    """Radial free fall from rest at r_start (thesis §6.2): E = sqrt(h(r_start)), falling in.

    **Arguments:**

    - `r`: the radius, in (0, r_start] (the observer falls inward).
    - `r_start`: the radius of rest, finite and > R (free fall from rest starts outside the
      horizon).
    - `theta`: the latitude (rad), in [-pi/2, pi/2] (default 0).
    - `phi`: the longitude (rad), finite (default 0).
    - `R`: the Schwarzschild radius, finite and > 0; keyword-only (default 1).

    **Returns:**

    The `Observer`, kind "fall".

    **Raises:**

    ValueError when a rule above is broken.
    """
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
    """Radial free fall from rest at infinity: E = 1, dr/dtau = -sqrt(R/r).

    **Arguments:**

    - `r`: the radius, finite and > 0.
    - `theta`: the latitude (rad), in [-pi/2, pi/2] (default 0).
    - `phi`: the longitude (rad), finite (default 0).
    - `R`: the Schwarzschild radius, finite and > 0; keyword-only (default 1).

    **Returns:**

    The `Observer`, kind "rain".

    **Raises:**

    ValueError when a rule above is broken.
    """
    R = _check_R(R)
    r = float(r)
    if not (math.isfinite(r) and r > 0):
        raise ValueError(f"observer.r must be finite and > 0, got r={r!r}.")
    return Observer(r, theta, phi, radial_velocity(RAIN, r, R=R).tolist(), R, kind="rain")


def radial_observer(kind, r, r_start=None, *, R=1.0) -> Observer:
    """A radial observer by name (or `RadialKind`) at (r, theta = 0, phi = 0).

    "canonic", "rain" or "fall" (from rest at r_start) -- the observers of the per-ray
    deflection APIs.

    **Arguments:**

    - `kind`: "canonic", "rain" or "fall", or a `RadialKind`.
    - `r`: the radius.
    - `r_start`: the radius of rest, required for "fall" (default None).
    - `R`: the Schwarzschild radius, keyword-only (default 1).

    **Returns:**

    The `Observer`.

    **Raises:**

    ValueError for an unknown kind, for "fall" without a finite r_start, and the kind's own
    rules (`canonic`, `rain`, `fall`).
    """
    return radial_kind(kind).observer(r, r_start, R=R)
