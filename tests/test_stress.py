"""Numerical stress grid (issue 6): observers at R(1 +- 10^-k), the deep interior, far
observers to 1e7 R, the photon sphere, beta up to 1 - 1e-9, fields of view from 0.01 to 179
degrees, images from 1x1 pixel; grazing rays within 1e-12 of the critical angle. Both
renderers, every precision. CI runs a subset at 8x6 pixels; `make stress`
(HYPOTHESIS_PROFILE=stress) the full grid at 32x18 with every configuration, plus 3840x2160
fast-path frames, and prints what each case measured.

What is asserted, per case and renderer:
- every status is a valid Status; every SPHERE landing point and every colour is finite;
- the per-pixel statuses equal the analytic capture criterion (the "exact" variant: b from
  the observer's own tetrad, the turning-point analysis in float64), except within one pixel
  of one of its status edges. Derivation: a pixel can change sides only if its omega lies
  within the working precision's rounding of a threshold; the threshold's image in the
  pixel grid then lies inside that pixel or next to it whenever omega changes across one
  pixel by more than its rounding, which holds at every case of the grid (the far cases
  are the tightest: a field 8 shadow radii high over at most 18 rows gives at least 0.4
  shadow radii per pixel, so omega changes across a pixel by a sizeable fraction of omega*,
  against float32's relative rounding of 6e-8);
- the reference (float64): the same rule, with MAX_STEPS allowed only in that band too;
- the thesis's pipeline (psi table, `docs/physics.md` §11) is held to the rule only where its
  table resolves the scene (canonic observers up to 1e3 R, float32 and float64): near the
  horizon (aberration) and far away (table spacing 1.57e-3 rad > shadow) its statuses are
  its approximation, which the harness measures; there the case asserts finiteness and
  records the misclassified count;
- a refusal (ValueError) only where the rules say so: sigma tables in float16 beyond
  r_obs ~ 330 R (omega* below float16's normal range)."""

import math
import os
import time

import numpy as np
import pytest

import fastpath
import reference
import scene as sc
from benchmarks.harness import _metrics
from scene import Status

FULL = os.environ.get("HYPOTHESIS_PROFILE") == "stress"
W, H = (32, 18) if FULL else (8, 6)
KS = range(1, 13) if FULL else (1, 6, 12)
FAR = (1e2, 1e3, 1e4, 1e5, 1e6, 1e7) if FULL else (1e2, 1e5, 1e7)
CONFIGS = (
    list(fastpath.configurations())
    if FULL
    else ["thesis", "thesis-f16", "thesis-f64", "sigma", "sigma-f16", "sigma-f64", "exact"]
)
B_C = 1.5 * math.sqrt(3.0)  # critical impact parameter, R = 1


def _scene(observer, *, r_sphere=50.0, width=W, height=H, **camera):
    data = {
        "observer": observer,
        "sky": {"r_sphere": r_sphere, "texture_width": 64},
        "camera": {"width": width, "height": height, "yaw_deg": 20.0, "pitch_deg": 5.0},
    }
    data["camera"].update(camera)
    return sc.from_dict(data)


def _generic(r, eps, direction):
    """A generic observer at r > R moving with speed beta = 1 - eps relative to the canonic
    one, tangentially (phi-hat) or radially outward: u = gamma (O_can + beta e), EF
    components."""
    s = math.sqrt(1.0 - 1.0 / r)
    beta = 1.0 - eps
    g = 1.0 / math.sqrt(eps * (2.0 - eps))
    if direction == "tangential":
        u = [g / s, 0.0, 0.0, g * beta]
    else:
        u = [g * (1.0 + beta) / s, g * beta * s, 0.0, 0.0]
    return {"kind": "generic", "r": r, "u": u}


def _cases():
    out = {}
    for k in KS:
        for sgn, tag in ((1, "+"), (-1, "-")):
            r = 1.0 + sgn * 10.0**-k
            out[f"rain r=1{tag}1e-{k}"] = _scene({"kind": "rain", "r": r})
            out[f"fall r=1{tag}1e-{k}"] = _scene({"kind": "fall", "r": r, "r_start": 3.0})
            out[f"canonic r=1{tag}1e-{k}"] = _scene({"kind": "canonic", "r": r})
    for r in (0.1, 0.01, 0.001):
        out[f"rain r={r}"] = _scene({"kind": "rain", "r": r})
        out[f"canonic r={r}"] = _scene({"kind": "canonic", "r": r})
        out[f"fall r={r}"] = _scene({"kind": "fall", "r": r, "r_start": 2.0})
    for r in FAR:
        # A field 8 shadow radii high, centred on the hole (psi~_c ~ b_c/r).
        fov = math.degrees(8.0 * B_C / r)
        for kind in ("canonic", "rain"):
            out[f"{kind} far r={r:g}"] = _scene(
                {"kind": kind, "r": r}, r_sphere=math.inf, fov_deg=fov, yaw_deg=0.0, pitch_deg=0.0
            )
    for kind in ("canonic", "rain"):
        out[f"{kind} photon sphere"] = _scene({"kind": kind, "r": 1.5})
    for eps in (1e-3, 1e-6, 1e-9):
        for d in ("tangential", "radial"):
            out[f"beta=1-{eps:.0e} {d}"] = _scene(_generic(4.0, eps, d))
    for fov in (0.01, 179.0):
        out[f"fov {fov} deg"] = _scene({"kind": "canonic", "r": 4.0}, fov_deg=fov)
    # (CI: the one-pixel image alone; each shape is a compile of every configuration, ~18 s)
    for w, h in ((1, 1), (1, 3), (3, 1)) if FULL else ((1, 1),):
        out[f"image {w}x{h}"] = _scene({"kind": "canonic", "r": 4.0}, width=w, height=h)
    return out


CASES = _cases()


def _band(status):
    """Pixels within one (Chebyshev) pixel of a status edge of the analytic map."""
    return _metrics.edge_band(status, status, 0)


def _check_result(res, shape):
    st = np.asarray(res.status)
    assert st.shape == shape and st.min() >= 0 and st.max() < len(Status)
    land = np.asarray(res.landing, np.float64)
    assert np.all(np.isfinite(land[st == Status.SPHERE]))
    assert np.all(np.isfinite(np.asarray(res.colour)))
    return st


def _resolved_by_thesis(s):
    o = s.observer
    return o.kind == "canonic" and float(o.r) <= 1e3


@pytest.mark.parametrize("name", list(CASES))
def test_stress_case(name, stress_log):
    s = CASES[name]
    shape = (s.camera.height, s.camera.width)
    truth = fastpath.render(s, "exact")
    st_true = _check_result(truth, shape)
    band = _band(st_true)
    row = {"pixels": int(st_true.size), "misclassified": {}, "refused": {}}
    ref = reference.render(s)
    st = _check_result(ref, shape)
    bad = (st != st_true) & ~band
    assert not bad.any(), f"reference: {int(bad.sum())} pixels off the analytic status"
    row["misclassified"]["reference"] = int((st != st_true).sum())
    for cfg_name in CONFIGS:
        cfg = fastpath.configurations()[cfg_name]
        try:
            res = fastpath.render(s, cfg)
        except ValueError as e:
            # Only the documented refusal: float16 sigma tables far away.
            assert cfg.table == "sigma" and cfg.dtype == "float16", (cfg_name, str(e))
            u = float(np.max(np.abs(np.asarray(sc.tetrad(s.observer)[0]))))
            assert "float16" in str(e) and (float(s.observer.r) > 300.0 or u > 32.0), str(e)
            row["refused"][cfg_name] = str(e)
            continue
        st = _check_result(res, shape)
        mis = st != st_true
        row["misclassified"][cfg_name] = int(mis.sum())
        if cfg.table != "psi" or (cfg.dtype != "float16" and _resolved_by_thesis(s)):
            bad = mis & ~band
            assert not bad.any(), f"{cfg_name}: {int(bad.sum())} pixels off the analytic status"
    stress_log.append((name, row))


def _critical_alpha(r):
    """Rest-frame angle to the centre of the critical ray of a canonic observer at r > 1.5 R:
    sin(alpha_c) = b_c sqrt(1 - R/r)/r (thesis §3)."""
    return math.asin(B_C * math.sqrt(1.0 - 1.0 / r) / r)


@pytest.mark.parametrize("r_obs", [4.0, 1e3] if FULL else [4.0])
def test_grazing_rays_near_the_critical_angle(r_obs, stress_log):
    """alpha = alpha_c (1 +- 10^-j), j = 3..12: the analytic status (HOLE inside, SPHERE
    outside) from the elliptic reference, the Kerr-Schild ODE (or MAX_STEPS, reported: its
    run time is bounded by max_steps, never a hang) and the table variants; dphi finite and
    growing like -ln(delta) (each decade of delta adds ln(10)/2 = 1.15 rad in the limit: the
    """
    ac = _critical_alpha(r_obs)
    r_sph = 50.0 if r_obs < 50.0 else math.inf  # a sphere inside the observer would catch all
    js = np.arange(3, 13)
    alpha = np.concatenate([ac * (1 - 10.0**-js), ac * (1 + 10.0**-js)])
    want = np.concatenate([np.full(js.size, Status.HOLE), np.full(js.size, Status.SPHERE)])
    st, dphi = reference.deflection(alpha, r_obs, r_sph)
    assert np.array_equal(st, want)
    d_out = dphi[js.size :]
    assert np.all(np.isfinite(d_out))
    # Strong-deflection limit: dphi = -ln(b/b_c - 1) + c + O((b - b_c) ln), and b - b_c is
    # linear in delta, so each decade adds ln 10 = 2.3026 rad from j = 6 on, where the
    # correction is below 1e-5; the reference's conditioning at j = 12, 1e-15 exp(dphi - 2)
    # ~ 1e-4 rad (docs/physics.md §10), sets the 1e-3 bound.
    per_decade = np.diff(d_out[3:])
    assert np.all(np.abs(per_decade - math.log(10.0)) < 1e-3), per_decade
    t0 = time.perf_counter()
    cfg = reference.ReferenceConfig(formulation="kerr_schild")
    st_ks, dphi_ks = reference.deflection(alpha, r_obs, r_sph, config=cfg)
    t_ks = time.perf_counter() - t0
    # The ODE at rtol 1e-12 tells the sides apart where delta >= 100 rtol (j <= 10); beyond,
    # its statuses are recorded, not asserted. MAX_STEPS, if any, is reported, never a hang.
    ok = (st_ks != Status.MAX_STEPS) & np.tile(js <= 10, 2)
    assert np.array_equal(st_ks[ok], want[ok]), st_ks
    assert np.all(np.isfinite(dphi_ks))
    row = {
        "kerr_schild_s": t_ks,
        "kerr_schild_max_steps": int((st_ks == Status.MAX_STEPS).sum()),
        "kerr_schild_misclassified": int((st_ks != want).sum()),
    }
    for name in ("sigma", "sigma-f64", "exact"):
        st_f, d_f = fastpath.deflection(alpha, r_obs, r_sph, config=name)
        assert np.all(np.isfinite(d_f))
        # float32 sigma resolves alpha_c (1 +- delta) only where delta exceeds its rounding
        # of omega (~1e-7 relative): the statuses are asserted from j = 3 to 6 there.
        sure = np.ones(alpha.size, bool) if name != "sigma" else np.tile(js <= 6, 2)
        assert np.array_equal(st_f[sure], want[sure]), name
        row[f"{name}_misclassified"] = int((st_f != want).sum())
    stress_log.append((f"grazing r_obs={r_obs:g}", row))


# The frequency shift over many decades of g (issue 20): the cases of the grid at the horizon
# (R(1 +- 1e-12)), deep inside, far away and at beta up to 1 - 1e-9, with sky.shift = "doppler".
SHIFT_CASES = [
    n for n in CASES
    if any(k in n for k in ("1e-12", "1e-06", "r=0.001", "far r=1e+07", "beta="))
]  # fmt: skip


def _shifted(s):
    import equinox as eqx

    return eqx.tree_at(lambda x: x.sky, s, sc.Sky(s.sky.r_sphere, s.sky.texture, shift="doppler"))


@pytest.mark.parametrize("name", SHIFT_CASES)
def test_shift_stress_case(name, stress_log):
    """g finite and > 0 on every SPHERE pixel, or a refusal naming the reason; the reference
    against the closed forms (tests/test_shift.py) within 64 eps, and for a generic observer
    given by its 4-velocity's float64 components, within their conditioning as well: <u, u>
    is -1 only to eps |u|^2 ~ eps gamma^2, which moves 1 - beta . d relative by as much (16
    eps gamma^2: 5.5e-8 at beta = 1 - 1e-9); sigma and exact against the reference within
    their own float32/float64 rounding bound (tests/test_shift.py's)."""
    import shift_forms as tsh  # tests/ is on sys.path

    s = _shifted(CASES[name])
    ref = reference.render(s)
    on = np.asarray(ref.status) == Status.SPHERE
    g = np.asarray(ref.g)
    assert np.all(np.isfinite(g[on]) & (g[on] > 0))
    row = {"sphere": int(on.sum()), "g_min": float(g[on].min()) if on.any() else None,
           "g_max": float(g[on].max()) if on.any() else None, "refused": {}}  # fmt: skip
    o = s.observer
    bound = np.full(g.shape, 64 * tsh.EPS64)
    if not o.radial:
        beta = tsh.static_frame_velocity(o)
        bound += 16 * tsh.EPS64 / (1.0 - float(beta @ beta))
    if o.radial or float(o.r) > float(o.R):
        rel = np.abs(g[on] / tsh.closed_form(s)[on] - 1.0)
        assert np.all(rel <= bound[on]), (name, float(np.max(rel / bound[on])))
        row["reference_closed_form_rel_max"] = float(rel.max()) if rel.size else None
    for cfg_name in ("thesis", "thesis-f64", "sigma", "sigma-f16", "exact"):
        cfg = fastpath.configurations()[cfg_name]
        try:
            res = fastpath.render(s, cfg)
        except ValueError as e:
            assert "float16" in str(e) or "frequency ratio" in str(e), (cfg_name, str(e))
            row["refused"][cfg_name] = str(e)
            continue
        fo = np.asarray(res.status) == Status.SPHERE
        fg = np.asarray(res.g, np.float64)
        assert np.all(np.isfinite(fg[fo]) & (fg[fo] > 0)), cfg_name
        both = fo & on
        if cfg.table != "psi" and both.any():
            b = tsh.sigma_bound(s, cfg.dtype) + bound
            rel = np.abs(fg / np.where(on, g, 1.0) - 1.0)
            assert np.all(rel[both] <= b[both]), (cfg_name, float(np.max(rel[both] / b[both])))
            row[f"{cfg_name}_rel_max"] = float(rel[both].max())
    stress_log.append((f"shift {name}", row))


# 3840x2160 frames take minutes on 2 cores: defined (collected) only in `make stress`.
if FULL:

    @pytest.mark.parametrize("config", ["thesis", "sigma", "sigma-f64"])
    def test_large_frame_is_finite(config, stress_log):
        """A 3840x2160 fast-path frame: finite, statuses valid; the reference at this size is
        issue 7's chunked render."""
        s = _scene({"kind": "canonic", "r": 4.0}, width=3840, height=2160, fov_deg=90.0)
        t0 = time.perf_counter()
        res = fastpath.render(s, config)
        st = _check_result(res, (2160, 3840))
        stress_log.append(
            (f"3840x2160 {config}", {"s": time.perf_counter() - t0, "sphere": int((st == 0).sum())})
        )


def test_the_grid_covers_what_issue_6_names():
    """The grid's own coverage: k = 1 and 12 on both sides, 1e-3 R, 1e7 R, beta = 1 - 1e-9,
    0.01 and 179 degrees, 1x1 pixel."""
    names = set(CASES)
    for must in (
        "rain r=1+1e-1",
        "rain r=1-1e-12",
        "canonic r=1+1e-12",
        "rain r=0.001",
        "canonic far r=1e+07",
        "canonic photon sphere",
        "beta=1-1e-09 tangential",
        "fov 0.01 deg",
        "fov 179.0 deg",
        "image 1x1",
    ):
        assert must in names, must
    for d in ("radial", "tangential"):
        o = CASES[f"beta=1-1e-09 {d}"].observer
        gamma = -float(sc.ef_inner(o.u, sc.canonic(4.0).u, 1.0 - 1.0 / 4.0))
        # 1 - beta^2 = 1e-9 (2 - 1e-9); beta = 1 - 1e-9 is stored to 1.1e-16 absolute, i.e.
        # 1.1e-7 relative in 1 - beta (measured: 2.8e-8): bound 1e-6.
        assert abs(gamma**-2 / (1e-9 * (2.0 - 1e-9)) - 1.0) < 1e-6
