"""The disk's crossings by the Kerr-Schild ODE (issue 31, part 3): the second, independent path
that checks the analytic crossings (`reference._disk`), and what `reference.render` reads for a
disk scene under formulation = "kerr_schild"."""

import functools as ft

import jax
import jax.numpy as jnp
import numpy as np

import scene as sc

from ._chunks import run_chunks
from ._initial import photon
from ._shard import bucket


def _ks_crossings_one(tetrad, x, d, R, r_sphere, energies, cfg, n_orders):
    """The first n_orders crossings of z = 0 of one ray by the Kerr-Schild ODE (the second,
    independent path: Hamiltonian flow in Cartesian Kerr-Schild, diffrax, an event at z = 0
    root-found on the dense output): n_orders solves, each from the last crossing to the
    next one (z changes sign; its condition sign(z) z with a downcrossing), or to the ray's
    own end (the sphere, the hole, escape: the formulation's events). Returns (r_k, phi_k,
    azimuth_k, E, L_z): r at each crossing, the swept angle and the global azimuth there (NaN
    where the ray ended first), and the photon's Killing energy and angular momentum about z
    (for g)."""
    import diffrax
    import optimistix as optx

    from ._geodesic import ks_rhs, ks_velocity
    from ._trace import _ev_escape, _ev_hole, _ev_sphere, _radii

    ph = photon(tetrad, x, R, d, energies=energies)
    r_obs = jnp.sqrt(jnp.sum(x * x))
    r_target, r_trig, r_esc = _radii(r_obs, r_sphere, ph.impact, R, cfg)
    side = jnp.where(r_obs < r_target, 1.0, -1.0)
    y = jnp.concatenate([ph.x, ph.p[1:], jnp.zeros((1,))])
    args = {"R": R, "r_target": r_target, "r_trig": r_trig, "r_esc": r_esc, "side": side,
            "E": ph.energy, "vel": ks_velocity}  # fmt: skip
    vz0 = ks_velocity(y, args)[2]
    s = jnp.where(x[2] != 0, jnp.sign(x[2]), jnp.where(vz0 != 0, jnp.sign(vz0), 1.0))

    def ev_plane(t, y, args, **kw):
        return args["s"] * y[2]

    event = diffrax.Event(
        (ev_plane, _ev_sphere, _ev_hole, _ev_escape),
        root_finder=optx.Newton(rtol=1e-14, atol=1e-14),
        direction=(False, False, None, None),
    )
    t0 = jnp.zeros(())
    alive = jnp.ones((), bool)
    radii, phis, azs = [], [], []
    for k in range(n_orders):
        sol = diffrax.diffeqsolve(
            diffrax.ODETerm(ks_rhs), diffrax.Dopri8(), t0=t0, t1=1e30, dt0=None, y0=y,
            args=dict(args, s=s * (-1.0) ** k), event=event, max_steps=cfg.max_steps,
            stepsize_controller=diffrax.PIDController(rtol=cfg.rtol, atol=cfg.atol),
            throw=False,
        )  # fmt: skip
        yf = sol.ys[-1]
        crossed = sol.event_mask[0] & alive
        radii.append(jnp.where(crossed, jnp.sqrt(jnp.sum(yf[0:3] ** 2)), jnp.nan))
        phis.append(jnp.where(crossed, yf[6], jnp.nan))
        azs.append(jnp.where(crossed, jnp.arctan2(yf[1], yf[0]), jnp.nan))
        alive = crossed
        y, t0 = yf, sol.ts[-1]
    return jnp.stack(radii), jnp.stack(phis), jnp.stack(azs), ph.energy, ph.ang_mom[2]


@ft.partial(jax.jit, static_argnames=("cfg", "n_orders"))
def _ks_chunk(tetrad, x, R, r_sphere, energies, dirs, cfg, n_orders):
    return jax.vmap(
        lambda d: _ks_crossings_one(tetrad, x, d, R, r_sphere, energies, cfg, n_orders)
    )(dirs)


def ks_disk_crossings(scene: sc.Scene, config=None, dirs=None):
    """(r (n, K), phi (n, K), azimuth (n, K), E (n,), L_z (n,)) of the scene's pixels' (or
    the given directions') crossings of z = 0 by the Kerr-Schild ODE formulation
    (`_ks_crossings_one`), K = max_order + 1: the check of the analytic crossings
    (`disk_crossings`) by an independent path, and what `reference.render` reads for a disk
    scene under formulation = "kerr_schild" (`ks_disk_result`)."""
    from ._config import ReferenceConfig

    cfg = config or ReferenceConfig(formulation="kerr_schild", rtol=1e-13, atol=1e-13)
    if dirs is None:
        dirs = sc.pixel_directions(scene.camera, jnp.float64).reshape(-1, 3)
    tetrad = sc.tetrad(scene.observer)
    energies = sc.tetrad_energies(scene.observer)
    x = scene.observer.position()
    K = scene.disk.max_order + 1
    n = dirs.shape[0]
    chunk = bucket(n, cfg.chunk)

    def program(te, xx, rr, r_sph, en, d):
        return _ks_chunk(te, xx, rr, r_sph, en, d, cfg, K)

    rep = [tetrad, x, scene.R, scene.r_sphere, energies]
    return run_chunks(program, rep, [jnp.asarray(dirs, jnp.float64)], n, chunk, desc="ks disk")


def ks_disk_result(scene: sc.Scene, config):
    """(r, azimuth, hit, g), each (n, K), of the scene's pixels by the Kerr-Schild ODE
    (`ks_disk_crossings` at the render's own tolerances): `disk_crossings`' form."""
    r, _, az, E, Lz = (np.asarray(v) for v in ks_disk_crossings(scene, config))
    disk = scene.disk
    hit = (r >= float(disk.r_inner)) & (r <= float(disk.r_outer))
    rr = np.where(hit, r, 2.0 * float(scene.R))
    g = np.asarray(sc.disk_ratio(E[:, None], Lz[:, None], rr, float(scene.R), np))
    return r, az, hit, np.where(hit, g, 0.0)
