"""The closed forms of the frequency ratio g and the fast path's rounding bound on it, shared
by tests/test_shift.py and tests/test_stress.py (docs/physics.md §2, §3, §16). Written from
the physics alone: nothing here comes from the renderers under test (the observer's state u
and the camera are the scene's inputs; the camera's rotation is rebuilt from yaw, pitch and
roll and checked against `scene.pixel_directions`, the shared convention)."""

import math

import jax.numpy as jnp
import numpy as np

import scene as sc

EPS64 = float(np.finfo(np.float64).eps)
EPS32 = float(np.finfo(np.float32).eps)


def static_frame_velocity(o) -> np.ndarray:
    """beta of the observer relative to the static observer at its position, in the camera
    basis (right, up, forward) = (phi-hat, theta-hat, -r-hat) of its standard frame (§3), from
    its EF 4-velocity u = (u^v, u^r, u^theta-hat, u^phi-hat) (§2): the static observer is
    O = d_v / sqrt(h) and its radial unit vector e = d_v / sqrt(h) + sqrt(h) d_r, so gamma =
    -<u, O> = E / sqrt(h) with E = h u^v - u^r, and u's static-frame components are (u^r /
    sqrt(h), u^theta, u^phi): beta = (u^phi sqrt(h), u^theta sqrt(h), -u^r) / E. The tetrad of a
    moving observer is the pure boost of the standard frame (§2), along which beta keeps its
    components. Outside the horizon only (no static observer inside)."""
    u = np.asarray(o.u, np.float64)
    r, R = float(o.r), float(o.R)
    h = (r - R) / r
    assert h > 0, "no static observer inside the horizon"
    E = h * u[0] - u[1]
    sh = math.sqrt(h)
    return np.array([u[3] * sh / E, u[2] * sh / E, -u[1] / E])


def camera_rotation(cam) -> np.ndarray:
    """The camera's rotation (§3): R = R_yaw R_pitch R_roll in (right, up, forward), yaw about
    up (positive to the right), pitch about right (positive up), roll about forward (positive
    turns right toward up); a pixel's rest-frame direction is R (x, y, 1) / |(x, y, 1)|."""
    y, p, q = (math.radians(float(v)) for v in (cam.yaw_deg, cam.pitch_deg, cam.roll_deg))
    ry = np.array([[math.cos(y), 0, math.sin(y)], [0, 1, 0], [-math.sin(y), 0, math.cos(y)]])
    rp = np.array([[1, 0, 0], [0, math.cos(p), math.sin(p)], [0, -math.sin(p), math.cos(p)]])
    rr = np.array([[math.cos(q), -math.sin(q), 0], [math.sin(q), math.cos(q), 0], [0, 0, 1]])
    return ry @ rp @ rr


def ndc(cam):
    """The pixel centres' NDC (x per column, y per row) as §3 defines them: x = (2 (i + 1/2)
    / W - 1) W / H tan(fov / 2), y = (1 - 2 (j + 1/2) / H) tan(fov / 2)."""
    W, H = int(cam.width), int(cam.height)
    t = math.tan(math.radians(float(cam.fov_deg)) / 2)
    x = (2 * (np.arange(W) + 0.5) / W - 1) * (W / H) * t
    y = (1 - 2 * (np.arange(H) + 0.5) / H) * t
    return x[None, :], y[:, None]


def pixel_directions(cam) -> np.ndarray:
    """(H, W, 3) rest-frame directions from `ndc` and `camera_rotation`, checked against the
    scene's camera model (the convention both renderers share) to 4 eps."""
    X, Y = ndc(cam)
    p = np.stack(np.broadcast_arrays(X, Y, np.ones_like(X)), axis=-1)
    p /= np.linalg.norm(p, axis=-1, keepdims=True)
    d = p @ camera_rotation(cam).T
    shared = np.asarray(sc.pixel_directions(cam, jnp.float64))
    assert np.abs(d - shared).max() <= 4 * EPS64, "the camera model differs from §3's"
    return d


def _radial_energy(o):
    """(E_o, |u^r|) of a radial observer from its state (§2: E = h u^v - u^r)."""
    u = np.asarray(o.u, np.float64)
    r, R = float(o.r), float(o.R)
    h = (r - R) / r
    return h * u[0] - u[1], abs(u[1]), h


def closed_form(s):
    """g per pixel in closed form (docs/physics.md §16): radial observers sqrt(h_s) /
    (E_o (1 - d_f) + d_f (E_o - |u_r|)) with E_o - |u_r| = h / (E_o + |u_r|) (no
    cancellation, across r = R too); others outside the horizon sqrt(h_s / h) /
    (gamma (1 - beta . d)) with beta relative to the static observer
    (`static_frame_velocity`)."""
    o = s.observer
    r, R = float(o.r), float(o.R)
    r_sph = float(s.r_sphere)
    hs = 1.0 if math.isinf(r_sph) else 1.0 - R / r_sph
    d = pixel_directions(s.camera)
    if o.radial:
        E, ur, h = _radial_energy(o)
        df = d[..., 2]
        den = E * (1.0 - df) + df * h / (E + ur)
        return np.sqrt(hs) / den
    assert r > R
    beta = static_frame_velocity(o)
    gamma = 1.0 / math.sqrt(1.0 - beta @ beta)
    return np.sqrt(hs / (1.0 - R / r)) / (gamma * (1.0 - d @ beta))


def energy_form(s):
    """The photon's energy per pixel as the linear form in the NDC that a table renderer
    evaluates, n E ~ x a + y b + c - m d (n = |(x, y, 1)|, m = n - 1 = q / (sqrt(q + 1) + 1),
    q = x^2 + y^2), with its coefficients up to a common factor, from the closed forms: for a
    radial observer n E = E_o (1 + m) + (k - E_o) n d_f, k = h / (E_o + |u_r|) and n d_f =
    (R (x, y, 1))_forward; for the others n (1 - beta . d) = 1 + m - beta' . (x, y, 1), beta'
    = R^T beta. The decomposition over (x, y, 1, m) is unique, so any correct evaluation forms
    these terms. Returns (X, Y, m, (a, b, c, d))."""
    o = s.observer
    X, Y = ndc(s.camera)
    q = X * X + Y * Y
    m = q / (np.sqrt(q + 1) + 1)
    Rot = camera_rotation(s.camera)
    if o.radial:
        E, ur, h = _radial_energy(o)
        k = h / (E + ur)
        a, b, c = ((k - E) * Rot[2, 0], (k - E) * Rot[2, 1], E + (k - E) * Rot[2, 2])
        return X, Y, m, (a, b, c, -E)
    bp = Rot.T @ static_frame_velocity(o)
    return X, Y, m, (-bp[0], -bp[1], 1.0 - bp[2], -1.0)


def sigma_bound(s, dt):
    """Per pixel, the relative rounding bound of the sigma/exact g in dt: n E = x a + y b + c -
    m d (`energy_form`) from coefficients cast to dt (eps/2 each) and the pixel's NDC in dt
    (eps/2 relative, moving each term by as much), four roundings of the sum, then sqrt(h_s)
    (1 + m) / (n E): three more roundings; eps (3 S / |n E| + 3), S the sum of the terms'
    magnitudes."""
    X, Y, m, (a, b, c, d) = energy_form(s)
    S = np.abs(X * a) + np.abs(Y * b) + abs(c) + np.abs(m * d)
    ne = X * a + Y * b + c - m * d
    return float(np.finfo(dt).eps) * (3.0 * S / np.abs(ne) + 3.0)
