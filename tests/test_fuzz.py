"""Property-based fuzzing of both renderers over the valid scene space (issue 6, first part):
every pixel finite; the two renderers' statuses agree; the image turns with camera roll;
a radial observer looking at the centre sees a left-right symmetric image. CI runs the "ci"
hypothesis profile (12 examples each, derandomised); `make stress` the "stress" profile
(10,000 each) and prints the counts (--hypothesis-show-statistics)."""

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

import fastpath
import reference
import scene as sc
from scene import Status

W = H = 6  # square: a 90-degree roll maps the pixel grid onto itself; one compile for all

log_r = st.floats(math.log(0.1), math.log(1e3))


@st.composite
def scenes(draw, centred=False):
    """A valid scene: radial observers (canonic, rain, fall) anywhere from 0.1 R to 1e3 R
    except within 1e-9 of the horizon for canonic; circular orbits above 1.6 R; spheres
    from 1.1 R to 1e3 R or at infinity, never at the observer's radius."""
    kind = draw(st.sampled_from(["canonic", "rain", "fall", "orbit"]))
    r = math.exp(draw(log_r))
    obs = {"kind": kind, "r": r}
    if kind == "canonic" and abs(r - 1.0) < 1e-9:
        r = obs["r"] = 1.0 + 1e-6
    if kind == "fall":
        obs["r_start"] = max(r, 1.0) * draw(st.floats(1.01, 10.0))
    if kind == "orbit":
        r = obs["r"] = max(r, 1.6)
        obs.update(
            r_turn=r,
            L=math.sqrt(0.5 * r * r / (r - 1.5)),
            psi_deg=draw(st.floats(0, 360)),
            zeta_deg=draw(st.floats(0, 90)),
        )
    r_sph = draw(st.one_of(st.just(math.inf), st.floats(1.1, 1e3)))
    if abs(r_sph - r) < 1e-6 * r:
        r_sph = 2.0 * r + 1.0
    cam = {"width": W, "height": H, "fov_deg": draw(st.floats(5.0, 150.0))}
    if not centred:
        cam.update(
            yaw_deg=draw(st.floats(-180, 180)),
            pitch_deg=draw(st.floats(-89, 89)),
            roll_deg=draw(st.floats(-180, 180)),
        )
    return {"observer": obs, "sky": {"r_sphere": r_sph, "texture_width": 64}, "camera": cam}


def _check_finite(res):
    s = np.asarray(res.status)
    assert s.shape == (H, W) and s.min() >= 0 and s.max() < len(Status)
    sphere = s == Status.SPHERE
    land = np.asarray(res.landing, np.float64)
    assert np.isfinite(land).all() and np.isfinite(np.asarray(res.colour)).all()
    # unit landing points: float32 rounding of a few operations, 1e-5 with a wide margin
    np.testing.assert_allclose(np.linalg.norm(land[sphere], axis=-1), 1.0, atol=1e-5)


@given(data=scenes())
def test_fuzz_both_renderers_finite_and_agreeing(data):
    s = sc.from_dict(data)
    ref = reference.render(s)
    _check_finite(ref)
    fast = fastpath.render(s, "sigma")
    _check_finite(fast)
    # Both decide statuses by exact thresholds (elliptic roots; sigma^2 bounds); they can only
    # disagree for a pixel within float32 rounding (6e-8 in sigma) of an edge, which a random
    # 36-pixel image hits with probability ~36 * 1e-7: one mismatch is allowed, not two.
    assert np.sum(np.asarray(ref.status) != np.asarray(fast.status)) <= 1


@given(data=scenes())
def test_fuzz_roll_turns_the_image(data):
    """Rolling the camera by 90 degrees (right axis toward up: content turns clockwise)
    permutes the pixels: np.rot90 (counter-clockwise) undoes it exactly, up to
    float64 rounding of the rotated directions (1e-12 rad, amplified near the shadow edge:
    statuses may flip only there, so at most one pixel may differ)."""
    a = sc.from_dict(data)
    cam = dict(data["camera"], roll_deg=data["camera"]["roll_deg"] + 90.0)
    b = sc.from_dict(dict(data, camera=cam))
    ra, rb = reference.render(a), reference.render(b)
    sa, sb = np.asarray(ra.status), np.rot90(np.asarray(rb.status), k=1)
    assert np.sum(sa != sb) <= 1
    ok = (sa == sb) & (sa == Status.SPHERE)
    lb = np.rot90(np.asarray(rb.landing), k=1)
    ang = sc.angle_between(np.asarray(ra.landing)[ok], lb[ok])
    dphi = np.abs(np.asarray(ra.dphi)[ok])
    # the landing is conditioned like exp(dphi) (docs/physics.md §10): 1e-12 exp(dphi - 2)
    assert np.all(ang <= 1e-9 + 1e-12 * np.exp(np.minimum(dphi, 30.0) - 2.0))


@given(data=scenes(centred=True))
def test_fuzz_radial_observer_facing_the_centre_sees_a_symmetric_image(data):
    """yaw = pitch = roll = 0 faces the direction of centre: for radial observers the scene
    is symmetric under x -> -x (mirror through the plane of forward and up), so the status
    map is left-right symmetric, for both renderers."""
    if data["observer"]["kind"] == "orbit":
        data = dict(data, observer={"kind": "rain", "r": data["observer"]["r"]})
    s = sc.from_dict(data)
    for res in (reference.render(s), fastpath.render(s, "sigma")):
        st_ = np.asarray(res.status)
        assert np.sum(st_ != st_[:, ::-1]) <= 2  # a mirrored pair on an edge: 2 pixels
