"""The thesis's program as it ran (issue 19): its polar arithmetic, the table read as a GPU
texture, its alpha frame (5.3.6), and §7.3's cone; "thesis" itself stays as it was."""

import math

import jax.numpy as jnp
import numpy as np
import pytest

import fastpath
import reference
import scene as sc
from benchmarks.commands import _cone
from benchmarks.harness import _catalogue as cat
from fastpath import FastConfig
from reference import Status

EPS64 = float(np.finfo(np.float64).eps)


# ------------------------------------------------------------------ the thesis's alpha frame
def _thesis_alpha(o):
    """cos(alpha) of (5.3.6) from the Schwarzschild components (a, b, c) = (dt/dtau, dr/dtau,
    dphi/dtau) of an equatorial observer, written as the thesis writes it."""
    r = float(o.r)
    h = 1 - 1 / r
    uv, ur, _, uph = (float(x) for x in o.u)
    a = uv - ur / h  # v = t + r*, dv = dt + dr/h
    b, c = ur, uph / r
    psi = h * a * a  # -<O_can, O_moving>^2 outside (5.2.3)
    return (
        -math.copysign(1.0, h) * a * b / (math.sqrt(psi * (psi - 1)) * math.sqrt(1 + r * r * c * c))
    )


def test_frame_angles_are_the_thesis_formulas_on_the_issue_example():
    # the issue's eccentric observer: r = 4 R, u^r = -0.3, L = 1.6; alpha_hat from (5.3.4),
    # cos alpha_hat = -b / (sqrt(psi - 1) sqrt(h)), alpha from (5.3.6)
    o = sc.orbit_state(4.0, 0.0, 0.0, -0.3, 1.6)
    a_hat, a = (float(x) for x in fastpath.frame_angles(
        fastpath.relative_velocity(o.r, o.u, o.R)))  # fmt: skip
    h = 0.75
    psi = h * (float(o.u[0]) - float(o.u[1]) / h) ** 2
    assert math.cos(a_hat) == pytest.approx(0.3 / (math.sqrt(psi - 1) * math.sqrt(h)), abs=1e-14)
    assert math.cos(a) == pytest.approx(_thesis_alpha(o), abs=1e-14)
    # the numbers the issue quotes, to their printed digit
    assert round(math.degrees(a), 1) == 52.6 and round(math.degrees(a_hat), 1) == 49.1


@pytest.mark.parametrize(
    "observer",
    [
        sc.orbit(4.2, 0.7, 0.5, 20.0, 2.0528388868009904),  # the catalogue's eccentric orbit
        sc.orbit_state(4.0, 0.3, 0.2, -0.3, 1.6),
        sc.orbit_state(6.0, 1.0, 0.8, 0.25, 2.2),  # outgoing, inclined
    ],
)
def test_thesis_frame_looks_along_the_observers_own_radial_unit_vector(observer):
    """The thesis's forward C_moving is the unit vector of the observer's rest space in the
    (t, r) plane, toward the centre; built here from the Kerr-Schild metric and the reference's
    tetrad, it is the third column of `thesis_basis` (its components in the boosted frame)."""
    g, _ = reference.ks_metric(jnp.asarray(observer.position()), 1.0)
    g = np.asarray(g)
    T = np.asarray(sc.tetrad(observer))  # rows u, right, up, forward (boosted frame)
    n = np.asarray(observer.position()) / float(observer.r)
    et, er = np.array([1.0, 0, 0, 0]), np.concatenate([[0.0], n])  # span of the (t, r) plane
    u = T[0]
    # X = x et + er with <X, u> = 0, then normalised and pointed inward
    x = -(er @ g @ u) / (et @ g @ u)
    X = x * et + er
    X /= math.sqrt(X @ g @ X)
    C = -X
    want = np.array([C @ g @ T[k] for k in (1, 2, 3)])
    beta = fastpath.relative_velocity(observer.r, observer.u, observer.R)
    got = np.asarray(fastpath.thesis_basis(beta))[:, 2]
    # float64 through the tetrad (a few products of O(1) terms) and one rotation: 1e-13
    np.testing.assert_allclose(got, want, atol=1e-13)
    assert abs(np.linalg.norm(want) - 1) < 1e-13  # C_moving is in the rest space


@pytest.mark.parametrize(
    "observer",
    [sc.rain(3.0, 0.2, 0.1), sc.fall(0.5, 4.0), sc.orbit(4.0, 0.7, 0.5, 4.0, 1.7888543819998317)],
)
def test_thesis_frame_is_the_boost_for_radial_and_circular_motion(observer):
    # alpha = alpha_hat when the motion has no tangential part (the rotation's normal is 0) or
    # no radial one (both 90 deg): F = I up to the rounding of arccos near 90 deg (~1e-16)
    F = np.asarray(fastpath.thesis_basis(
        fastpath.relative_velocity(observer.r, observer.u, observer.R)))  # fmt: skip
    np.testing.assert_allclose(F, np.eye(3), atol=4 * EPS64)


# ------------------------------------------------------------------------- polar arithmetic
POLAR64 = FastConfig(arithmetic="polar", dtype="float64")


@pytest.mark.parametrize(
    "name", ["typical", "orbit", "orbit-eccentric", "horizon-in-1e-2", "interior-0.1", "far-1e4"]
)
def test_polar_arithmetic_in_float64_is_the_vector_port(name):
    """In float64, the thesis's polar chain and the port's vector form are the same map: they
    differ by rounding only. Bound per pixel: ~40 roundings of eps each, amplified by the
    arcsin/arccos steps' 1/sin(chi) (chi the pixel's angle to the nearest axis: motion, centre,
    the sky's pole) and by the table's slope |dphi/dpsi| where the pixel reads it."""
    s = cat.load(name, width=64, height=36).frames[0]
    a = fastpath.render(s, FastConfig(dtype="float64"))
    b = fastpath.render(s, POLAR64)
    sa, sb = np.asarray(a.status), np.asarray(b.status)
    assert (sa == sb).all()
    ok = sa == Status.SPHERE
    err = sc.angle_between(np.asarray(a.landing)[ok], np.asarray(b.landing)[ok])
    dirs = np.asarray(sc.pixel_directions(s.camera, np.float64))[ok]
    axes = [fastpath.motion_axis(s, "thesis")]
    axes = [ax / np.linalg.norm(ax) for ax in axes if np.linalg.norm(ax) > 0]
    axes.append(np.array([0.0, 0.0, 1.0]))  # the direction of centre (its opposite by |cos|)
    sin_chi = min(np.sqrt(1 - np.minimum((dirs @ ax) ** 2, 1)).min() for ax in axes)
    L = np.asarray(a.landing)[ok]
    sin_pole = np.sqrt(1 - np.minimum(L[:, 2] ** 2, 1)).min()
    table = fastpath.make_table(float(s.observer.r), float(s.r_sphere), 1.0, "thesis-f64")
    slope = np.abs(np.diff(np.asarray(table.dphi))).max() / (math.pi / 1999)
    bound = 40 * EPS64 * (1 / sin_chi + 1 / sin_pole) * (1 + slope)
    assert err.max() <= bound, (err.max(), bound)


def test_static_observer_skips_the_aberration_as_the_thesis_does():
    # a canonic observer has beta = 0: the thesis's pipeline of §5.1 (5 polar switches, no
    # motion frame, M2 the identity)
    s = cat.load("typical", width=48, height=27).frames[0]
    M1, M2, _, bm, moving = fastpath._psi_polar.matrices(
        s.observer, fastpath.configurations()["thesis-gpu"], sc.camera_rotation(s.camera)
    )
    assert float(bm) == 0.0 and not bool(moving)
    np.testing.assert_array_equal(np.asarray(M2), np.eye(3))


# --------------------------------------------------------------------- the table as a texture
def _table():
    return fastpath.make_table(4.0, 50.0, 1.0, "thesis")


def test_default_read_is_the_ideal_read_bit_for_bit():
    t = _table()
    psi = jnp.linspace(0.0, math.pi, 10007, dtype=jnp.float32)
    a = fastpath.lookup(t, psi)
    b = fastpath.lookup(t, psi, FastConfig())
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y))


def test_texel_centres_read_each_texel_at_its_centre_and_r16f_rounds_it():
    t = _table()
    N = t.psi.shape[0]
    i = np.arange(1, N - 1)
    # just past texel i's centre (at the centre itself, psi N/pi - 1/2 may round a hair below
    # i, and the 8-bit weight truncates to 255/256 of the previous texel, as hardware would)
    psi = jnp.asarray((i + 0.5 + 1e-6) * math.pi / N)
    sphere = np.asarray(t.status)[i] == Status.SPHERE
    for storage, dt in (("r32f", np.float32), ("r16f", np.float16)):
        cfg = FastConfig(storage=storage, addressing="texel-centres", filtering="8bit",
                         dtype="float64")  # fmt: skip
        st, d = fastpath.texture_read(t, psi, cfg)
        # the texel as stored: the float32 upload, rounded to the texture's format
        want = np.asarray(t.dphi)[i].astype(np.float32).astype(dt).astype(np.float64)
        # within 1/256 past a texel centre the 8-bit weight is 0: the texel itself, as stored
        np.testing.assert_array_equal(np.asarray(d)[sphere], want[sphere])
        np.testing.assert_array_equal(np.asarray(st), np.asarray(t.status)[i])


def test_eight_bit_weights_are_multiples_of_1_256():
    t = _table()
    N = t.psi.shape[0]
    x = np.random.default_rng(3).uniform(100, 1800, 4000)
    psi = jnp.asarray(x * math.pi / (N - 1))
    cfg = FastConfig(filtering="8bit", dtype="float64")
    _, d = fastpath.texture_read(t, psi, cfg)
    i = np.floor(x).astype(int)
    d0, d1 = np.asarray(t.dphi)[i], np.asarray(t.dphi)[i + 1]
    ok = (np.asarray(t.status)[i] == Status.SPHERE) & (np.asarray(t.status)[i + 1] == Status.SPHERE)
    ok &= np.abs(d1 - d0) > 1e-6
    w = (np.asarray(d)[ok] - d0[ok]) / (d1[ok] - d0[ok])
    # The weight recovered from the blend: the blend and the subtraction round at eps on
    # |dphi| <= ~20 rad, divided by |d1 - d0| > 1e-6, so w carries <= 2 eps 20 / 1e-6 ~ 1e-8;
    # times 256 that is < 3e-6 (atol below). It is never above the exact fraction
    # (truncation), within the same 1e-8.
    err_w = 2 * EPS64 * max(np.abs(d0[ok]).max(), np.abs(d1[ok]).max()) / 1e-6
    np.testing.assert_allclose(w * 256, np.round(w * 256), atol=256 * err_w)
    assert (w <= (x - i)[ok] + err_w).all()


def test_study_fields_apply_only_to_psi_tables():
    with pytest.raises(ValueError, match="arithmetic='polar' models the thesis's program"):
        FastConfig(table="sigma", table_size=2048, arithmetic="polar")
    with pytest.raises(ValueError, match="storage must be one of"):
        FastConfig(storage="r8")


# ----------------------------------------------------------------------------- §7.3's cone
@pytest.mark.parametrize(
    ("scene_name", "config", "magnification"),
    [
        # looking back on a radial fall the two axes (motion, centre) coincide and the last
        # arcsin (the centre frame's) sets the peak: no magnification after it
        ("fall-fast", "thesis-gpu", 1.0),
        ("fall-fast", "thesis-gpu-f16", 1.0),
        # ahead on the orbit the motion frame's arcsin is followed by the aberration, which
        # stretches angles at the forward axis by sqrt((1 + beta)/(1 - beta)) = 2.41 (beta 0.71)
        ("orbit-fast", "thesis-gpu", math.sqrt((1 + 0.5**0.5) / (1 - 0.5**0.5))),
    ],
)
def test_polar_arithmetic_shows_the_cone_of_sqrt_eps_over_2(scene_name, config, magnification):
    """The peak of the canonic direction's error at the axis is sqrt(eps/2) times the
    aberration's magnification. Bounds: below, the pixel one pitch from the axis (the grid's
    pitch is 40/41 sqrt(eps/2)) has 1 - cos(chi) = 0.238 eps, under the half spacing below 1
    (eps/4): correctly rounded, z = 1 and its whole angle, 40/41 = 0.976 of sqrt(eps/2), is
    lost (what is measured, in all three cases); its roundings can at worst give z = 1 -
    eps/2 instead, the angle sqrt(eps) back, an error of (sqrt 2 - 40/41) = 0.44 of it; above,
    z carries up to ~4 roundings (three products and two sums of M1 c), so the loss
    sqrt(2 |dz|) is at most sqrt(4 eps) = 2.8 sqrt(eps/2)."""
    cfg = fastpath.configurations()[config]
    cone = _cone.narrow(scene_name, cfg, 41)
    d = cone["direction"]
    ratio = d["peak"] / (cone["predicted_rad"] * magnification)
    assert math.sqrt(2) - 40 / 41 <= ratio <= 2.9, (ratio, d)
    assert d["peak"] >= 10 * d["background"], d  # a cone: far above its surroundings
    assert d["cone_radius_pred"] > 0


def test_the_vector_port_has_no_cone_ahead():
    # the port keeps directions as vectors: ahead on the orbit its error is its float32
    # background everywhere (no arcsin at the motion axis; the centre is 90 deg away)
    cone = _cone.narrow("orbit-fast", fastpath.configurations()["thesis"], 41)
    d = cone["direction"]
    assert d["peak"] <= 3 * d["background"] + 4 * float(np.finfo(np.float32).eps), d
    assert d["peak"] < 0.01 * cone["predicted_rad"]


# --------------------------------------------------------------------- the §6 trajectories
def test_trajectory_drift_is_second_order_and_zero_where_it_must_be():
    """Against the exact worldlines: the eccentric orbit's RK4 with the Euler/trapezoid time
    step and the Verlet fall are second order in dtau overall (docs/physics.md §9), so halving
    dtau divides the drift by ~4 (3-5: the orders' next terms); the circular orbit is a fixed
    point of the scheme (u' = 0, u'' = 0 exactly) and the controlled fall has no integrator:
    both drift by rounding only."""
    from benchmarks.commands import _drift

    ecc = {dt: _drift.orbit_drift(20.0, 2.0528388868009904, dt) for dt in (0.2, 0.1)}
    ratio = np.abs(ecc[0.2]["dr"]).max() / np.abs(ecc[0.1]["dr"]).max()
    assert 3.0 <= ratio <= 5.0, ratio
    fall = {dt: _drift.fall_drift(3.0, dt, 1.0) for dt in (0.1, 0.05)}  # to the horizon
    ratio = np.abs(fall[0.1]["verlet"]["dr"]).max() / np.abs(fall[0.05]["verlet"]["dr"]).max()
    assert 3.0 <= ratio <= 5.0, ratio
    assert fall[0.1]["controlled"]["max_abs_du"] <= 4 * EPS64
    circ = _drift.orbit_drift(4.0, 1.7888543819998317, 0.1)
    # one revolution, ~560 steps of ~10 operations each, at r = 4: 1e-12 R is far above it
    assert np.abs(circ["dr"]).max() < 1e-12 and circ["tau"].size > 500
