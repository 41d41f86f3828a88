"""Per-pixel comparison of two renders of the same scene (the fast path against the reference):
angular error of the landing points, the status confusion matrix, error statistics overall and
in bands near status edges, and the CIEDE2000 colour difference. Pure numpy/scipy/colour: no
physics here, only the comparison of two RenderResults."""

import numpy as np
import scipy.ndimage as ndi

import diskio
import scene as sc
from scene import Status

QUANTILES = {"median": 50.0, "p90": 90.0, "p99": 99.0, "p99.9": 99.9}
STATUS_NAMES = [s.name for s in Status]


def stats(values) -> dict:
    """count, median, p90, p99, p99.9 and max of a 1-D sample (None when it is empty).
    Quantiles use numpy's default linear interpolation between order statistics."""
    v = np.asarray(values, np.float64).ravel()
    out = {"count": int(v.size)}
    for k, q in QUANTILES.items():
        out[k] = float(np.percentile(v, q)) if v.size else None
    out["max"] = float(np.max(v)) if v.size else None
    out["mean"] = float(np.mean(v)) if v.size else None
    return out


def folded_angle(d) -> np.ndarray:
    """|d| folded into [0, pi] (rad): the angle between two directions that differ by d in one
    plane (windings dropped)."""
    d = np.abs(np.asarray(d, np.float64)) % (2 * np.pi)
    return np.minimum(d, 2 * np.pi - d)


def angular_error(landing_a, landing_b, mask) -> np.ndarray:
    """Angle (rad) between two landing-direction maps (h, w, 3), stably as
    atan2(|a x b|, a . b) (scene.angle_between); NaN outside mask. A non-finite landing
    inside mask counts as the worst error, pi (it must show in the statistics, not vanish)."""
    a = np.asarray(landing_a, np.float64)
    b = np.asarray(landing_b, np.float64)
    err = np.full(a.shape[:2], np.nan)
    with np.errstate(invalid="ignore"):
        e = sc.angle_between(a[mask], b[mask])
    err[mask] = np.where(np.isfinite(e), e, np.pi)
    return err


def confusion(status_ref, status_fast) -> np.ndarray:
    """Status confusion matrix (n, n): rows the reference's status, columns the fast path's,
    in Status order."""
    n = len(Status)
    r = np.asarray(status_ref, np.int64).ravel()
    f = np.asarray(status_fast, np.int64).ravel()
    for name, s in (("reference", r), ("fast path", f)):
        if s.size and (s.min() < 0 or s.max() >= n):
            raise ValueError(
                f"{name} status values must lie in [0, {n}), got {s.min()}..{s.max()}."
            )
    return np.bincount(r * n + f, minlength=n * n).reshape(n, n)


def status_edges(status) -> np.ndarray:
    """Pixels with a 4-neighbour of another status (both sides of every edge)."""
    s = np.asarray(status)
    e = np.zeros(s.shape, bool)
    dv = s[1:, :] != s[:-1, :]
    dh = s[:, 1:] != s[:, :-1]
    e[1:, :] |= dv
    e[:-1, :] |= dv
    e[:, 1:] |= dh
    e[:, :-1] |= dh
    return e


def edge_band(status_ref, status_fast, k: int) -> np.ndarray:
    """Pixels within k pixels (Chebyshev distance) of a status edge of either map; k = 0 gives
    the edge pixels themselves."""
    if isinstance(k, bool) or not isinstance(k, int) or k < 0:
        raise ValueError(f"band width k must be an integer >= 0 pixels, got {k!r}.")
    e = status_edges(status_ref) | status_edges(status_fast)
    if k == 0 or not e.any():
        return e
    return ndi.binary_dilation(e, structure=np.ones((3, 3), bool), iterations=k)


def linear_srgb_to_lab(rgb) -> np.ndarray:
    """Linear sRGB (..., 3) -> CIE L*a*b* (D65), by colour-science."""
    colour = diskio.colour_science()

    xyz = colour.RGB_to_XYZ(np.asarray(rgb, np.float64), "sRGB", apply_cctf_decoding=False)
    return colour.XYZ_to_Lab(xyz, colour.RGB_COLOURSPACES["sRGB"].whitepoint)


def delta_e_2000(rgb_a, rgb_b) -> np.ndarray:
    """CIEDE2000 difference of two linear-sRGB images, per pixel (colour-science)."""
    colour = diskio.colour_science()

    return colour.delta_E(linear_srgb_to_lab(rgb_a), linear_srgb_to_lab(rgb_b), method="CIE 2000")


# The reference's landing point is itself ill-conditioned on rays that wind many times: near
# the critical impact b_c, dphi = -ln|b/b_c - 1| + c (c ~ 2), so a relative error e_b in b
# moves dphi by e_b exp(dphi - c). With e_b ~ 1e-15 (a few float64 ulp through the tetrad
# and the photon's constants) this is the reference's own uncertainty (docs/physics.md §10).
REFERENCE_B_RTOL = 1e-15
CONDITIONED_RAD = 1e-6  # pixels whose reference uncertainty exceeds this are set apart


def reference_uncertainty(dphi) -> np.ndarray:
    """Estimated landing uncertainty (rad) of the reference from float64 rounding of b alone,
    REFERENCE_B_RTOL * exp(dphi - 2): 1e-15 rad at dphi = 2, 1e-6 at 22.7, 0.1 at 34.2. The
    estimate used where a reference render carries no bound of its own
    (`RenderResult.uncertainty`, which `compare` prefers)."""
    return REFERENCE_B_RTOL * np.exp(np.minimum(np.abs(np.asarray(dphi, np.float64)), 700.0) - 2.0)


def reference_bound(ref) -> np.ndarray:
    """The reference's per-pixel landing uncertainty (rad): its certified bound
    (`reference.render(..., uncertainty=True)`, docs/physics.md §13) where it carries one,
    else the estimate `reference_uncertainty` from dphi, else inf (unknown); 0 off the
    sphere."""
    on = np.asarray(ref.status) == Status.SPHERE
    u, dphi = getattr(ref, "uncertainty", None), getattr(ref, "dphi", None)
    if u is None:  # no bound: estimated from dphi, else unknown (inf)
        u = np.full(on.shape, np.inf) if dphi is None else reference_uncertainty(dphi)
    u = np.asarray(u, np.float64)
    return np.where(on, u, 0.0)


def compare(ref, fast, *, band: int = 2, ref_magnification=None) -> tuple:
    """ref, fast: RenderResults of the same scene. Returns (summary dict, maps dict).

    summary: pixels; status counts of each; the confusion matrix; misclassified; error
    statistics (rad) of the landing angle over pixels that reach the sphere in both, "all",
    "edge" (within `band` pixels of a status edge) and "interior" (the rest), and
    "conditioned" (pixels whose reference uncertainty, `reference_bound`, is at most
    CONDITIONED_RAD; the others, and pixels whose fate the reference cannot certify
    (reference_status_uncertain), are counted as reference_ill_conditioned); CIEDE2000
    statistics over all pixels and the image metrics (`image_metrics`: NMSE, DSSIM), both
    None when either result has no colour (a partial result: status and landing); g_rel:
    statistics of the frequency ratio's relative error (`ratio_error`) over "all", "edge"
    and "interior", None unless both carry g; mu_rel: |mu / mu_ref - 1| of the magnification
    by band where the reference's stencil reached the sphere (`magnification_error`), with
    parity mismatches and the reference's own relative error bound, None unless fast carries
    a magnification and ref_magnification (a `reference.Magnification`) is given (a disk
    scene's metrics by crossing order: `_disk_metrics.disk_compare`).
    maps: error_rad (NaN where not both SPHERE), misclassified (bool), delta_e (0 without
    colours), edge (bool), g_rel where both carry g, mu_rel where it is scored."""
    s_ref, s_fast = np.asarray(ref.status), np.asarray(fast.status)
    if s_ref.shape != s_fast.shape:
        raise ValueError(f"status maps differ in shape: {s_ref.shape} vs {s_fast.shape}.")
    both = (s_ref == Status.SPHERE) & (s_fast == Status.SPHERE)
    err = angular_error(ref.landing, fast.landing, both)
    edge = edge_band(s_ref, s_fast, band)
    unc = reference_bound(ref)
    # pixels whose fate the reference cannot certify (a certified bound of inf, any status:
    # `reference.uncertainty`, |b - b_c| within rounding) are ill-conditioned too
    raw = getattr(ref, "uncertainty", None)
    fate_unknown = np.zeros(s_ref.shape, bool) if raw is None else ~np.isfinite(np.asarray(raw))
    ill = ((s_ref == Status.SPHERE) & ~(unc <= CONDITIONED_RAD)) | fate_unknown  # inf: ill
    cm = confusion(s_ref, s_fast)
    colours = getattr(ref, "colour", None) is not None and getattr(fast, "colour", None) is not None
    de = delta_e_2000(ref.colour, fast.colour) if colours else np.zeros(s_ref.shape)
    summary = {
        "pixels": int(s_ref.size),
        "width": int(s_ref.shape[1]),
        "height": int(s_ref.shape[0]),
        "status_names": STATUS_NAMES,
        "status_counts_reference": {
            n: int(v) for n, v in zip(STATUS_NAMES, cm.sum(1), strict=True)
        },
        "status_counts_fast": {n: int(v) for n, v in zip(STATUS_NAMES, cm.sum(0), strict=True)},
        "confusion": cm.tolist(),
        "misclassified": int(cm.sum() - np.trace(cm)),
        "nonfinite_landing": int(np.sum(both & ~np.all(np.isfinite(fast.landing), axis=-1))),
        "band_px": band,
        "error_rad": {
            "all": stats(err[both]),
            "edge": stats(err[both & edge]),
            "interior": stats(err[both & ~edge]),
            "conditioned": stats(err[both & ~ill]),
        },
        "reference_ill_conditioned": int(ill.sum()),
        "reference_status_uncertain": int(fate_unknown.sum()),
        "reference_uncertainty_max_rad": float(np.max(unc[np.isfinite(unc)], initial=0.0)),
        "reference_uncertainty_unbounded": int(np.sum(~np.isfinite(unc))),
        "reference_uncertainty_certified": getattr(ref, "uncertainty", None) is not None,
        "delta_e_2000": stats(de) if colours else None,
        "image": image_metrics(ref.colour, fast.colour) if colours else None,
    }
    g_rel = ratio_error(ref, fast, both)
    summary["g_rel"] = None
    if g_rel is not None:  # both carry g (a sky with shift = "doppler")
        summary["g_rel"] = {
            "all": stats(g_rel[both]),
            "edge": stats(g_rel[both & edge]),
            "interior": stats(g_rel[both & ~edge]),
        }
    maps = {"error_rad": err, "misclassified": s_ref != s_fast, "delta_e": de, "edge": edge}
    if g_rel is not None:
        maps["g_rel"] = g_rel
    summary["mu_rel"] = None
    if ref_magnification is not None and getattr(fast, "magnification", None) is not None:
        summary["mu_rel"], maps["mu_rel"] = magnification_error(ref_magnification, fast, both, edge)
    return summary, maps


def magnification_error(ref_mag, fast, both, edge):
    """(summary, map) of |mu_fast / mu_ref - 1| where the reference's magnification is
    defined (`ok`) and both reach the sphere: statistics over "all", "edge", "interior",
    the parity mismatches (sign of mu), and the reference's own error bound relative to mu."""
    mu = np.asarray(fast.magnification, np.float64)
    ok = both & np.asarray(ref_mag.ok)
    rel = np.full(mu.shape, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel[ok] = np.abs(mu[ok] / ref_mag.mu[ok] - 1.0)
        ref_rel = np.asarray(ref_mag.error)[ok] / np.abs(ref_mag.mu[ok])
    summary = {
        "all": stats(rel[ok]),
        "edge": stats(rel[ok & edge]),
        "interior": stats(rel[ok & ~edge]),
        "parity_mismatch": int(np.sum(np.sign(mu[ok]) != np.sign(ref_mag.mu[ok]))),
        "reference_rel_error": stats(ref_rel),
    }
    return summary, rel


def ratio_error(ref, fast, mask):
    """|g_fast / g_ref - 1| per pixel, the relative error of the frequency ratio, NaN outside
    mask; None when either result has no g. A non-finite or non-positive g inside mask counts
    as the worst error, inf (it must show in the statistics)."""
    gr, gf = getattr(ref, "g", None), getattr(fast, "g", None)
    if gr is None or gf is None:
        return None
    gr, gf = np.asarray(gr, np.float64), np.asarray(gf, np.float64)
    out = np.full(gr.shape, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.abs(gf[mask] / gr[mask] - 1.0)
    out[mask] = np.where(np.isfinite(e) & (gf[mask] > 0), e, np.inf)
    return out


# SSIM's constants (Wang, Bovik, Sheikh & Simoncelli 2004): a Gaussian window of sigma 1.5 px
# truncated at 3.5 sigma (their 11 x 11), K1 = 0.01, K2 = 0.03 of the data range L. The
# renders are linear and unbounded (HDR), so L is the reference channel's own maximum.
SSIM_SIGMA, SSIM_K1, SSIM_K2 = 1.5, 0.01, 0.03


def nmse(ref, img) -> np.ndarray:
    """Normalised mean squared error per channel, sum |I_ref - I|^2 / sum |I_ref|^2, the
    image metric of the EHT code comparisons (Gold et al. 2020), of linear renders (h, w, c);
    inf where the reference channel is all zero and img is not (0 where both are)."""
    a, b = np.asarray(ref, np.float64), np.asarray(img, np.float64)
    num = np.sum((a - b) ** 2, axis=(0, 1))
    den = np.sum(a * a, axis=(0, 1))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, num / den, np.where(num > 0, np.inf, 0.0))


def dssim(ref, img) -> np.ndarray:
    """Structural dissimilarity (1 - SSIM) / 2 per channel of linear renders (h, w, c): the
    mean SSIM over the image with `SSIM_SIGMA`, `SSIM_K1`, `SSIM_K2` and L the reference
    channel's maximum (0 for identical images, up to 1)."""
    a, b = np.asarray(ref, np.float64), np.asarray(img, np.float64)
    out = []
    for k in range(a.shape[-1]):
        x, y = a[..., k], b[..., k]
        L = float(np.max(x)) if np.max(x) > 0 else 1.0
        c1, c2 = (SSIM_K1 * L) ** 2, (SSIM_K2 * L) ** 2

        def g(v):
            return ndi.gaussian_filter(v, SSIM_SIGMA, truncate=3.5, mode="reflect")

        mx, my = g(x), g(y)
        vx, vy, cxy = g(x * x) - mx * mx, g(y * y) - my * my, g(x * y) - mx * my
        s = ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2))
        out.append((1.0 - float(np.mean(s))) / 2.0)
    return np.asarray(out)


def image_metrics(ref_colour, colour) -> dict:
    """The field's image metrics of two linear-sRGB renders, per channel R, G, B: NMSE
    (`nmse`) and DSSIM (`dssim`)."""
    n, d = nmse(ref_colour, colour), dssim(ref_colour, colour)
    return {
        "nmse": dict(zip("RGB", map(float, n), strict=True)),
        "dssim": dict(zip("RGB", map(float, d), strict=True)),
    }


def error_image(maps) -> tuple:
    """The EXR error map: (h, w, 4) float32 channels and their names, and g_rel where the
    renders carry g, mu_rel where the magnification is scored, disk_order_mismatch (0/1) and
    disk_radius_rel_k<k> on a disk scene. error_rad, g_rel and mu_rel
    are 0 where undefined (not SPHERE in both); misclassified and edge are 0/1."""
    err = np.nan_to_num(maps["error_rad"], nan=0.0)
    chans = [err, maps["misclassified"], maps["delta_e"], maps["edge"]]
    names = ("error_rad", "misclassified", "delta_e_2000", "edge_band")
    if "g_rel" in maps:
        chans.append(np.nan_to_num(maps["g_rel"], nan=0.0, posinf=np.finfo(np.float32).max))
        names += ("g_rel",)
    if "mu_rel" in maps:
        chans.append(np.nan_to_num(maps["mu_rel"], nan=0.0, posinf=np.finfo(np.float32).max))
        names += ("mu_rel",)
    for name in sorted(k for k in maps if k.startswith("disk_")):  # the disk's, by order
        chans.append(np.nan_to_num(np.asarray(maps[name], np.float64), nan=0.0))
        names += (name,)
    return np.stack(chans, axis=-1).astype(np.float32), names


def pareto_front(times, errors) -> np.ndarray:
    """Boolean mask of the points not dominated in (time, error), both minimised: no other
    point is at least as good in both and better in one. NaN errors are never on the front."""
    t = np.asarray(times, np.float64)
    e = np.asarray(errors, np.float64)
    ok = np.isfinite(t) & np.isfinite(e)
    front = np.zeros(t.shape, bool)
    for i in np.flatnonzero(ok):
        better_eq = ok & (t <= t[i]) & (e <= e[i])
        strictly = better_eq & ((t < t[i]) | (e < e[i]))
        front[i] = not strictly.any()
    return front


def blockiness(coord, mask) -> dict:
    """How many table samples cover a pixel: s = the larger |difference| of the table
    coordinate (in table intervals) to the right and lower neighbours, over pixels in mask
    with such a neighbour in mask. s < 1: several pixels share one table interval, so
    the linear reading is visibly piecewise (the thesis's blockiness, §5.2).
    Returns the median s, the fraction of pixels with s < 1, the pixels one interval covers
    at the 99th percentile, 1 / (1st percentile of s) (None when that percentile is 0: over
    1% of neighbours read the same value; a minimum would be 0 anyway where neighbours sit
    symmetrically about the axis to the centre), and the table intervals the masked pixels
    span altogether (max - min of the coordinate)."""
    c = np.asarray(coord, np.float64)
    m = np.asarray(mask, bool)
    # pixels with both a right and a lower neighbour (the last row and column have one
    # direction only, which would read s = 0 along a ramp in the other direction)
    dx = np.where(m[:-1, 1:] & m[:-1, :-1], np.abs(np.diff(c, axis=1))[:-1, :], np.nan)
    dy = np.where(m[1:, :-1] & m[:-1, :-1], np.abs(np.diff(c, axis=0))[:, :-1], np.nan)
    s = np.fmax(dx, dy)
    v = s[np.isfinite(s)]
    if v.size == 0:
        return {
            "pixels": 0,
            "samples_per_pixel_median": None,
            "undersampled_fraction": None,
            "pixels_per_sample_p99": None,
            "intervals_spanned": None,
        }
    p1 = float(np.percentile(v, 1.0))
    return {
        "pixels": int(v.size),
        "samples_per_pixel_median": float(np.median(v)),
        "undersampled_fraction": float(np.mean(v < 1.0)),
        "pixels_per_sample_p99": float(1.0 / p1) if p1 > 0 else None,
        "intervals_spanned": float(np.ptp(c[m])),
    }


def shadow_radius_px(status) -> float:
    """Apparent shadow size of a centred shadow: the radius (pixels) of the disc with the
    area of the pixels that do not reach the sphere."""
    s = np.asarray(status)
    return float(np.sqrt(np.sum(s != Status.SPHERE) / np.pi))


def jitter(fast_series, ref_series) -> dict:
    """The fast path's shadow-size series against the reference's along a trajectory: the
    difference (rms, max |.|) and the roughness (rms second difference) of each; the ring
    "vibration" (thesis §4) is roughness of the fast series beyond the reference's."""
    f = np.asarray(fast_series, np.float64)
    r = np.asarray(ref_series, np.float64)
    d = f - r
    out = {
        "frames": int(f.size),
        "diff_rms_px": float(np.sqrt(np.mean(d * d))),
        "diff_max_px": float(np.max(np.abs(d))),
    }
    if f.size >= 3:
        out["roughness_fast_px"] = float(np.sqrt(np.mean(np.diff(f, 2) ** 2)))
        out["roughness_reference_px"] = float(np.sqrt(np.mean(np.diff(r, 2) ** 2)))
    return out
