"""The thin disk per pixel (issue 31, part 3): each pixel's crossings of the plane z = 0, their
radii from the exact solution (`reference._orbit`), azimuths, whether they lie on the disk, their
frequency ratios, and the pixel's colour from the disk's emission (`scene._disk`).
docs/physics.md §19. G = c = 1; lengths in units of R.

Crossings. The backward ray stays in its orbit plane, spanned by r_hat (the observer's unit
position) and t_hat (`reference.photon`'s tangent): its direction after sweeping phi is
n(phi) = cos(phi) r_hat + sin(phi) t_hat, which lies in z = 0 where cos(phi) r_hat_z +
sin(phi) t_hat_z = 0, i.e. at phi_k = phi_0 + k pi, phi_0 = atan2(-r_hat_z, t_hat_z) mod pi in
[0, pi) (the line of nodes); an observer in the plane (r_hat_z = 0) is not a crossing of its
own, so there phi_0 = pi. A ray whose orbit plane is the disk's plane (r_hat_z = t_hat_z = 0,
measure zero: an observer in z = 0 looking along it) meets the infinitely thin disk edge-on
and crosses it nowhere: no crossing is counted (documented rule). Crossing k lies on the disk
where r_inner <= r_k <= r_outer (r_k = radius_at(phi_k); NaN where the ray has ended before
phi_k: no crossing)."""

import functools as ft
import math

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import PartitionSpec

import scene as sc
from analytic import (
    OUTER,
    OrbitPlan,
    line_of_nodes,
    orbit_angles,
    x_clamp,
    x_closed,
    x_ends,
    x_newton,
)
from scene import Status

from . import _local
from ._chunks import run_chunks
from ._initial import photon
from ._orbit import batch_angles, batch_closed, photon_plan, radius_of, rays_last
from ._shard import bucket
from ._trace import trace_finish_legs, trace_plan

_EPS64 = float(np.finfo(np.float64).eps)


def crossing_geometry(ph, r_obs, n_orders):
    """(phi_k (K,), azimuth_k (K,), in_plane) of one ray's first K = n_orders crossings of
    z = 0 (module docstring): the swept angles of the line of nodes, the global azimuths of
    the ray's direction there, and the in-plane rule's mask."""
    r_hat = ph.x / r_obs
    t = ph.tangent
    phi0, in_plane = line_of_nodes(r_hat[2], t[2])
    phis = phi0 + math.pi * jnp.arange(n_orders, dtype=jnp.float64)
    n = jnp.cos(phis)[:, None] * r_hat + jnp.sin(phis)[:, None] * t
    az = jnp.arctan2(n[:, 1], n[:, 0])
    return phis, az, in_plane


# A chunk's crossings run as the orbit's programs (`reference._orbit`: the plan here, with the
# crossings' geometry; the anchor angles; the closed form at each crossing; the Newton step
# here, with the disk's tests), rays on the last axis from the plan on. In a render the first
# pass shares the sky's programs (`_sky_disk_chunk`): one photon, the roots once, and the
# anchor angles from the sky's own legs where they are the same integrals.


def _disk_parts(ph, r_obs, r_sphere, R, n_orders):
    phis, az, in_plane = crossing_geometry(ph, r_obs, n_orders)
    plan = photon_plan(ph, r_obs, r_sphere, R)
    return plan, phis, az, in_plane, ph.energy, ph.ang_mom[2]


@ft.partial(jax.jit, static_argnames=("n_orders",))
def _disk_plan(tetrad, x, R, r_sphere, energies, dirs, n_orders):
    def one(d):
        ph = photon(tetrad, x, R, d, energies=energies)
        return _disk_parts(ph, jnp.sqrt(jnp.sum(x * x)), r_sphere, R, n_orders)

    plan, phis, az, in_plane, energy, lz = jax.vmap(one)(dirs)
    return (*rays_last(plan, phis), az, in_plane, energy, lz)


def shared_legs(plan: OrbitPlan, outward):
    """Where the sky's two legs (`analytic.swept_plan`) are the orbit's anchor angles, the
    same integrals argument for argument: an inward ray in the outer region that turns at the
    periapsis x2 on its way out to the sphere (leg 1 = [0, x2] = Psi(0), leg 2 = [x_s, x2] =
    Psi(x_end)), most of a far observer's rays; elsewhere (the shadow's complex roots, the
    inner region, outward rays) the legs run from the observer, not the anchor."""
    return (plan.form == OUTER) & ~outward & (plan.status == Status.SPHERE) & (plan.x_end < 0)


@ft.partial(jax.jit, static_argnames=("n_orders",))
def _sky_disk_plan(tetrad, x, R, r_sphere, energies, dirs, n_orders=1):
    """The sky's plan (`reference._trace.trace_plan`) and the disk's (with the geometry of its
    n_orders crossings) in one program: the photon once, and `analytic.orbit_plan` calls
    `turning_points` argument for argument as `swept_plan` does, so that XLA can compute the
    roots once (not checked in the compiled program; per 491k rays at 960x540, with the first
    crossing's geometry only, this program took 0.125 s, the sky's plan alone ~0.08 s and the
    disk's own ~0.10 s, in separate runs on 2026-12-23)."""

    def one(d):
        ep = trace_plan(tetrad, x, d, R, r_sphere, energies)
        parts = _disk_parts(ep.photon, ep.r_obs, r_sphere, R, n_orders)
        return ep, parts, shared_legs(parts[0], ep.photon.outward)

    ep, (plan, phis, *rest), share = jax.vmap(one)(dirs)
    return ep, (*rays_last(plan, phis), *rest), share


@jax.jit
def _sky_finish_legs(plans, R):
    """The sky's second program (`reference._trace.trace_finish`) with its legs, rays last."""
    ray, legs = jax.vmap(lambda p: trace_finish_legs(p, R))(plans)
    return ray, legs.T


@jax.jit
def _fill_angles(plan, psis, j, R):
    """psis (P, n) with the anchor angles of rays j computed (`analytic.orbit_angles`); an
    index out of range changes nothing (a device without rays to fill: `_fill_angles_local`)."""
    sub = jax.tree.map(lambda f: f[..., j], plan)
    return psis.at[:, j].set(orbit_angles(sub, R), mode="drop")


@jax.jit
def _fill_angles_local(plan, psis, jj, R):
    """`_fill_angles` on each device's block: jj (D m,) the rays' indices local to their
    device's block (`reference._local.split`)."""
    specs = (jax.tree.map(_local.rays_last, plan), _local.rays_last(psis), _local.rays_last(jj),
             PartitionSpec())  # fmt: skip
    return _local.on_devices(_fill_angles.__wrapped__, specs, specs[1], plan, psis, jj, R)


@jax.jit
def _disk_gate(x, orb, xk, err):
    """The clamped closed form and where the Newton step is taken: where the bound on the
    closed form's rounding (`analytic.closed_error`) exceeds 8 eps |u|, so that a crossing
    without the step is within 8 eps of r (on the disk catalogue at 160x90 the step moves
    those by at most 2.0 eps |u|; tests/test_disk.py checks its bound) and the step is taken
    where it matters (near the critical ray, where D is small, and where x's terms are large
    against u; at 960x540 3.8 % of the m87 view's crossings, 74 % of the static observer's at
    10 R)."""
    xc = x_clamp(orb, xk)
    u = 1.0 / jnp.sqrt(jnp.sum(x * x)) + xc
    return xc, jnp.isfinite(xc) & ~(err <= 8.0 * _EPS64 * jnp.abs(u))


@jax.jit
def _disk_newton(R, orb, xc, apsi, j):
    """The Newton step at the gathered crossings j (flat indices into (K, n)), rays last."""
    n = xc.shape[-1]
    sub = jax.tree.map(lambda f: f[j % n], orb)
    return x_newton(sub, xc.reshape(-1)[j], apsi.reshape(-1)[j], R, True)


@jax.jit
def _disk_newton_into(R, orb, xc, apsi, j, out):
    """out (K, n) with the Newton step from xc taken at the gathered crossings j
    (`_disk_newton`; a batch padded with a repeated index steps it from xc again, the same
    number), the gather, step and scatter in one program (an eager scatter per batch cost
    ~0.9 ms, more than the step on 512 crossings); an index out of range changes nothing (a
    device without crossings to step: `_newton_local`)."""
    new = _disk_newton(R, orb, xc, apsi, j)
    return out.reshape(-1).at[j].set(new, mode="drop").reshape(out.shape)


@jax.jit
def _disk_finish(x, R, r_in, r_out, orb, phis, xc, in_plane, energy, lz):
    r_obs = jnp.sqrt(jnp.sum(x * x))
    rk = radius_of(x_ends(orb, phis, xc), r_obs, phis)
    rk = jnp.where(in_plane, jnp.nan, rk)
    hit = (rk >= r_in) & (rk <= r_out)
    g = sc.disk_ratio(energy, lz, jnp.where(hit, rk, 2.0 * R), R)
    # back to rays first, (n, K); and whether crossing k = K (the next) is reached
    nxt = phis[-1] + math.pi <= orb.phi_end + orb.end_slack
    return rk.T, hit.T, jnp.where(hit, g, 0.0).T, nxt & ~in_plane


@jax.jit
def _disk_newton_where(R, orb, xc, apsi, need):
    """The Newton step at every crossing (K, n), kept where need holds: the gather's numbers
    (the step is elementwise), for chunks where most crossings need it."""
    return jnp.where(need, x_newton(orb, xc, apsi, R, True), xc)


@jax.jit
def _angles_where(plan, psis, share, R):
    """psis (P, n) where share holds, else the plan's own anchor angles (every ray's computed:
    for chunks where most rays' legs are not their anchor angles)."""
    return jnp.where(share, psis, orbit_angles(plan, R))


_GATHER = 512  # a gathered batch (one compiled size; several calls if more)
# Above these fractions of a chunk, compute everywhere instead of gathering: a gathered batch
# of 512 anchor angles costs ~1.2-1.8 ms, the whole chunk of 16384 ~8.9 ms (m87's, 2-core
# CPU); a batch of 512 Newton steps (`_disk_newton_into`) ~0.6 ms, the chunk's ~7 ms
_DENSE = 1 / 5
_DENSE_NEWTON = 1 / 3


def _gathered(mask, dense=_DENSE, local=False):
    """The flat indices where mask (host) holds, padded with the first to a multiple of
    `_GATHER`, as device batches of `_GATHER`; None where more than the fraction dense of the mask
    holds (then the caller computes everywhere: inside the horizon no ray's legs are its
    anchor angles, and most crossings near the hole take the Newton step; in batches of 512
    the fall's view at 960x540 took 4.1 s against the sky's 0.6, computed everywhere 1.3-1.6 s,
    on 2026-12-23). With local and several devices, one batch: the indices split by device
    (`reference._local.split`)."""
    mask = np.asarray(mask)
    j = np.flatnonzero(mask)
    if j.size > dense * mask.size:
        return None
    if not j.size:
        return []
    if local and _local.devices() > 1:
        return _local.split(j, mask.size)[0]
    jj = np.full(-(-j.size // _GATHER) * _GATHER, j[0])
    jj[: j.size] = j
    return [jnp.asarray(jj[s : s + _GATHER], jnp.int32) for s in range(0, jj.size, _GATHER)]


@jax.jit
def _newton_local(R, orb, xc, apsi, jj):
    """`_disk_newton_into` from xc (1, n) on each device's block: jj (D m,) the crossings'
    indices local to their device's block (`reference._local.split`), out of range dropped."""
    last = _local.rays_last
    specs = (PartitionSpec(), jax.tree.map(last, orb), last(xc), last(apsi), last(jj), last(xc))
    return _local.on_devices(_disk_newton_into.__wrapped__, specs, specs[2], R, orb, xc, apsi, jj,
                             xc)  # fmt: skip


def _newton(R, orb, xc, apsi, need):
    """xc (K, n) with the Newton step taken where need holds: gathered to those crossings
    where they are few (`_DENSE_NEWTON`), else everywhere and kept where need holds. With
    several devices and K = 1 (the first crossings), one call a chunk, each device stepping
    its own (`reference._local`)."""
    batches = _gathered(need, _DENSE_NEWTON, xc.shape[0] == 1)
    if batches is None:
        return _disk_newton_where(R, orb, xc, apsi, need)
    if not isinstance(batches, list):
        return _newton_local(R, orb, xc, apsi, batches)
    out = xc
    for js in batches:
        out = _disk_newton_into(R, orb, xc, apsi, js, out)
    return out


@jax.jit
def _first_closed(plan, psis, phis):
    """`batch_closed` with its rounding estimate at the first crossing phis[:1] of phis (K, n),
    the slice inside the program (eager, a slice of an array split over the devices cost
    ~1.5 ms a chunk: 0.15-0.2 s of a 1920x1080 frame)."""
    return batch_closed(plan, psis, phis[:1], True)


@jax.jit
def _first_finish(x, R, r_in, r_out, orb, phis, xc, in_plane, energy, lz):
    """`_disk_finish` at the first crossing phis[:1] of phis (K, n) (`_first_closed`)."""
    return _disk_finish(x, R, r_in, r_out, orb, phis[:1], xc, in_plane, energy, lz)


@jax.jit
def _later(x, R, r_in, r_out, orb, phis, in_plane, energy, lz, j):
    """(r, hit, g) (m, K - 1) of the rays j's later crossings phis[1:] (phis (K, n)), from
    their orbits gathered from the chunk's (rays last): the closed form and the Newton step at
    every one (these rays pass near the photon sphere, where most crossings need it), in one
    program."""
    sub = jax.tree.map(lambda f: f[..., j], orb)
    ph = phis[1:, j]
    xk, apsi = x_closed(sub, ph)
    xc = x_clamp(sub, xk)
    xc = jnp.where(jnp.isfinite(xc), x_newton(sub, xc, apsi, R, True), xc)
    return _disk_finish(x, R, r_in, r_out, sub, ph, xc, in_plane[j], energy[j], lz[j])[:3]


@jax.jit
def _later_local(x, R, r_in, r_out, orb, phis, in_plane, energy, lz, jj):
    """`_later` on each device's block: jj (D m,) the rays' indices local to their device's
    block (`reference._local.split`); rows (D m, K - 1) in jj's order."""
    rep, last = PartitionSpec(), _local.rays_last
    specs = (rep, rep, rep, rep, jax.tree.map(last, orb), last(phis), last(in_plane),
             last(energy), last(lz), last(jj))  # fmt: skip
    rows = PartitionSpec(sc.MESH_AXIS, None)
    return _local.on_devices(_later.__wrapped__, specs, (rows,) * 3, x, R, r_in, r_out, orb, phis,
                             in_plane, energy, lz, jj)  # fmt: skip


def _crossings(x, R, r_in, r_out, plan, psis, phis, az, in_plane, energy, lz):
    """A chunk's crossings (r, azimuth, hit, g), each (n, K), from its plan, anchor angles and
    crossing geometry (phis (K, n), az (n, K)). Every ray's first crossing: the closed form,
    and the Newton step gathered to the crossings whose closed form is ill-conditioned (few
    where the observer is far: 3.8 % of the m87 view's; most where it is near; the gather
    needs the mask on the host: one small transfer per chunk). Then the crossings k >= 1 of
    the few rays that reach them (0.3 % of the m87 view's rays, 3 % of the static observer's
    at 10 R, 7 % of the fall's), gathered in one batch (`_later_size`) from the same orbits
    (their plan and anchor angles are not computed again), each with the Newton step (`_later`);
    NaN for the others, as the full computation gives them, and no azimuth where there is no
    crossing."""
    orb, xk, apsi, err = _first_closed(plan, psis, phis)
    xc, need = _disk_gate(x, orb, xk, err)
    xc = _newton(R, orb, xc, apsi, need)
    first = _first_finish(x, R, r_in, r_out, orb, phis, xc, in_plane, energy, lz)
    rk, hit, g, nxt = (np.asarray(v) for v in first)
    K = phis.shape[0]
    n = rk.shape[0]
    if K > 1:
        r_all, hit_all, g_all = np.full((n, K), np.nan), np.zeros((n, K), bool), np.zeros((n, K))
        r_all[:, :1], hit_all[:, :1], g_all[:, :1] = rk, hit, g
        rk, hit, g = r_all, hit_all, g_all
        j = np.flatnonzero(nxt)
        if j.size and _local.devices() > 1:  # (each device its own rays: `reference._local`)
            jj, parts, m = _local.split(j, n)
            out = _later_local(x, R, r_in, r_out, orb, phis, in_plane, energy, lz, jj)
            for v, o in zip(out, (rk, hit, g), strict=True):
                _local.scatter(np.asarray(v), parts, m, o[:, 1:])
        elif j.size:
            jj = jnp.asarray(np.pad(j, (0, _later_size(j.size, n) - j.size), mode="edge"),
                             jnp.int32)  # fmt: skip
            out = _later(x, R, r_in, r_out, orb, phis, in_plane, energy, lz, jj)
            rk[j, 1:], hit[j, 1:], g[j, 1:] = (np.asarray(v)[: j.size] for v in out)
    az = np.where(np.isnan(rk), np.nan, np.asarray(az))
    return rk, az, hit, g


def _disk_chunk(tetrad, x, R, r_sphere, energies, r_in, r_out, dirs, n_orders):
    """One chunk's crossings k < n_orders by the disk's own programs (its plan, its anchor
    angles: `reference._orbit.batch_angles`)."""
    plan, phis, *rest = _disk_plan(tetrad, x, R, r_sphere, energies, dirs, n_orders)
    return _crossings(x, R, r_in, r_out, plan, batch_angles(plan, R), phis, *rest)


def _sky_disk_chunk(tetrad, x, R, r_sphere, energies, r_in, r_out, dirs, n_orders=1):
    """One chunk's sky (`reference._image._trace_chunk`'s Ray, the same numbers) and its
    crossings k < n_orders: the sky's two programs with the disk's plan and the legs beside
    them (`_sky_disk_plan`, `_sky_finish_legs`), the anchor angles of the rays whose legs are
    not theirs computed apart (`shared_legs`: 0.6 % of the m87 view's rays, the shadow), then
    `_crossings`. On the m87 view at 960x540 (30 chunks of 16384) the sky's programs take
    0.54 s, with the disk's first crossings beside them 0.77 s, where the disk's own chain
    alone takes 0.55 s (docs/performance.md). The anchor angles' R_F runs its fixed 29
    steps, as the sky's legs do (Carlson's stopping criterion, `analytic.rf_pair`'s
    adaptive, cost more than it saved on arrays of rays: 10.7 against 8.8 ms per chunk)."""
    ep, (plan, phis, *rest), share = _sky_disk_plan(tetrad, x, R, r_sphere, energies, dirs,
                                                    n_orders)  # fmt: skip
    ray, psis = _sky_finish_legs(ep, R)
    batches = _gathered(~np.asarray(share), local=True)
    if batches is None:
        psis = _angles_where(plan, psis, share, R)
    elif not isinstance(batches, list):  # (each device its own rays: `reference._local`)
        psis = _fill_angles_local(plan, psis, batches, R)
    else:
        for js in batches:
            psis = _fill_angles(plan, psis, js, R)
    return ray, _crossings(x, R, r_in, r_out, plan, psis, phis, *rest)


_MORE = 512  # the smallest batch of later crossings


def _later_size(m, n):
    """The batch that m of a chunk's n rays' later crossings run in, one call a chunk: m
    rounded up to a power of two, at least `_MORE`, at most n (a few compiled sizes). In
    batches of 512 the fall's view at 1920x1080 (137,026 such rays) took 0.58-0.69 s, one
    call a chunk 0.40-0.46 s, the same numbers (2026-12-25, 2-core AMD EPYC)."""
    return min(max(_MORE, 1 << (m - 1).bit_length()), n)


def _rep(scene, tetrad, x, energies):
    return [tetrad, x, scene.R, scene.r_sphere, energies, scene.disk.r_inner, scene.disk.r_outer]


def disk_crossings(scene: sc.Scene, dirs, tetrad, x, energies, chunk=16384):
    """(r (n, K), azimuth (n, K), hit (n, K), g (n, K)) of the (n, 3) rest-space directions'
    crossings k = 0 .. max_order of the scene's disk by the disk's own programs (numpy
    arrays; g 0 off the disk; r and the azimuth NaN where the ray has ended before the
    crossing or lies in the disk's plane). chunk: 16384 (the crossings' chain of programs
    and its transfers per chunk cost ~30 % more in chunks of 4096). A render takes
    `sky_and_disk`, the same crossings beside the sky's trace."""
    dirs = jnp.asarray(dirs, jnp.float64)
    K = scene.disk.max_order + 1

    def program(te, xx, rr, r_sph, en, ri, ro, dd):
        return _disk_chunk(te, xx, rr, r_sph, en, ri, ro, dd, K)

    size = bucket(dirs.shape[0], chunk)
    return run_chunks(program, _rep(scene, tetrad, x, energies), [dirs], dirs.shape[0], size,
                      desc="disk")  # fmt: skip


def sky_and_disk(scene: sc.Scene, dirs, tetrad, x, energies, chunk=16384, progress=False):
    """(Ray, (r, azimuth, hit, g)) of the (n, 3) directions: the sky's trace (the numbers of
    `reference.trace_directions`, elliptic) and the disk's crossings (`disk_crossings`'
    form and numbers), run beside the sky's programs (`_sky_disk_chunk`)."""
    dirs = jnp.asarray(dirs, jnp.float64)
    n = dirs.shape[0]
    K = scene.disk.max_order + 1
    size = bucket(n, chunk)

    def program(te, xx, rr, r_sph, en, ri, ro, dd):
        return _sky_disk_chunk(te, xx, rr, r_sph, en, ri, ro, dd, K)

    return run_chunks(program, _rep(scene, tetrad, x, energies), [dirs], n, size, progress,
                      "reference + disk")  # fmt: skip
