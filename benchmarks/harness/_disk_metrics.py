"""The disk's metrics by crossing order (issue 34, part 1): what `compare` reports on a scene
with a [disk], per order k = 0 .. max_order (the direct image, the lensing ring, the photon
ring, ...), against the reference's crossings (docs/physics.md §19).

Per pixel and order the renders carry the crossing's radius r_k (NaN where the ray has ended
before it), its global azimuth, whether it lies on the disk (hit) and the disk matter's
frequency ratio g_k. The pixel's *visible order* is its first crossing on the disk (what an
opaque disk shows; none: the sky or the hole), and a band is "edge" within `band` pixels of a
change of visible order in either render, "interior" elsewhere."""

import numpy as np

import diskio
import scene as sc

from ._metrics import delta_e_2000, edge_band, folded_angle, image_metrics, stats

BANDS = ("all", "edge", "interior")


def visible_order(hit) -> np.ndarray:
    """(H, W) int: the first k with a crossing on the disk, -1 where there is none."""
    hit = np.asarray(hit, bool)
    return np.where(hit.any(axis=-1), np.argmax(hit, axis=-1), -1)


def _luminance(rgb) -> np.ndarray:
    """CIE Y of linear sRGB (colour-science's sRGB matrix, the Y row)."""
    colour = diskio.colour_science()
    return np.asarray(rgb, np.float64) @ colour.RGB_COLOURSPACES["sRGB"].matrix_RGB_to_XYZ[1]


def _crossings(res) -> tuple:
    """A render's crossings as the emission model takes them: r, azimuth and g in float64
    whatever the render's dtype (a float32 render's crossings evaluated in float32 moved a
    texel edge under a few pixels: m87's order-0 flux by 3.2e-3 between the same crossings
    in float32 and float64), and hit as bool."""
    r = np.asarray(res.disk_radius, np.float64)
    az = np.asarray(res.disk_phi, np.float64)
    g = np.asarray(res.disk_g, np.float64) if res.disk_g is not None else np.ones(r.shape)
    return r, az, g, np.asarray(res.disk_hit).astype(bool)


def order_flux(s: sc.Scene, res) -> np.ndarray:
    """(K,) the luminance (CIE Y of linear sRGB, summed over pixels) each order adds to the
    image, by the scene's one emission model (`scene.disk_emission`): for an opaque disk a
    pixel's first crossing on the disk, for a thin disk every crossing on it."""
    r, az, g, hit = _crossings(res)
    K = r.shape[-1]
    shown = hit if s.disk.opacity == "thin" else visible_order(hit)[..., None] == np.arange(K)
    out = np.zeros(K)
    for k in range(K):
        m = shown[..., k]
        if m.any():
            out[k] = float(np.sum(_luminance(sc.disk_emission(s, r[m, k], az[m, k], g[m, k]))))
    return out


def order_images(s: sc.Scene, res) -> tuple:
    """Each order's image apart (the report's sub-images): ((H, W, 3K) float32 linear RGB,
    channels "R.k<k>", "G.k<k>", "B.k<k>"), order k's emission (`scene.disk_emission`, with
    the render's g where it has one) wherever its crossing k lies on the disk, whatever lies
    in front of it, black elsewhere: the n = k image of a disk seen through its other
    crossings (GHW 2019's Fig. 2)."""
    r, az, g, hit = _crossings(res)
    H, W, K = r.shape
    out, names = np.zeros((H, W, 3 * K), np.float32), []
    for k in range(K):
        m = hit[..., k]
        if m.any():
            out[m, 3 * k : 3 * k + 3] = sc.disk_emission(s, r[m, k], az[m, k], g[m, k])
        names += [f"{c}.k{k}" for c in "RGB"]
    return out, tuple(names)


def _disk_image(ref, fast, on, delta_e):
    """(CIEDE2000 statistics over the pixels on, NMSE and DSSIM of the two images with every
    other pixel black), (None, None) without both colours; delta_e: the frame's CIEDE2000
    map when the caller has it (`metrics.compare`'s), else computed here."""
    if getattr(ref, "colour", None) is None or getattr(fast, "colour", None) is None:
        return None, None
    cr, cf = (np.where(on[..., None], np.asarray(c, np.float64), 0.0)
              for c in (ref.colour, fast.colour))  # fmt: skip
    de = delta_e_2000(ref.colour, fast.colour) if delta_e is None else delta_e
    return stats(np.asarray(de)[on]), image_metrics(cr, cf)


def disk_compare(s: sc.Scene, ref, fast, band: int = 2, delta_e=None) -> tuple:
    """(summary, maps) of a renderer's disk against the reference's on one frame.

    summary: `orders`, one entry per k with the pixels where each has a crossing on the disk
    (`hits_reference`, `hits_fast`), those where only one has (`hit_mismatch`), and over the
    pixels where both have: |dr| / r (`radius_rel`), the azimuth error (`azimuth_rad`,
    |d phi| folded into [0, pi]) and |g / g_ref - 1| (`g_rel`, where both carry g), each by
    band (BANDS); the order's flux (`order_flux`) in each and its relative difference
    (`flux_rel`); the disk image, the pixels where either render shows the disk
    (`disk_pixels`; the reference's alone for a renderer without crossings): CIEDE2000
    statistics over them (`delta_e_2000`) and NMSE and DSSIM per channel of the two images
    with every other pixel black (`image`; both None without colours); `order_confusion`
    ((K + 1) x (K + 1): rows the reference's visible order, columns the renderer's, index
    0 = none, k + 1 = order k) and `order_mismatch` (pixels off its diagonal). For a
    renderer that returned no crossings, only the disk image (`orders` None).
    delta_e: the frame's CIEDE2000 map if already computed (`metrics.compare`'s maps).
    maps: disk_radius_rel_k<k> (0 where not both on the disk) and disk_order_mismatch."""
    hr = np.asarray(ref.disk_hit, bool)
    vr = visible_order(hr)
    if getattr(fast, "disk_radius", None) is None:
        on = vr >= 0
        de, image = _disk_image(ref, fast, on, delta_e)
        return {"orders": None, "disk_pixels": int(on.sum()), "delta_e_2000": de,
                "image": image, "opacity": s.disk.opacity, "band_px": band}, {}  # fmt: skip
    K = hr.shape[-1]
    hf = np.asarray(fast.disk_hit, bool)
    vf = visible_order(hf)
    edge = edge_band(vr, vf, band)
    cm = np.bincount((vr + 1).ravel() * (K + 1) + (vf + 1).ravel(), minlength=(K + 1) ** 2)
    cm = cm.reshape(K + 1, K + 1)
    fr, ff = order_flux(s, ref), order_flux(s, fast)
    rr, rf = np.asarray(ref.disk_radius, np.float64), np.asarray(fast.disk_radius, np.float64)
    pr, pf = np.asarray(ref.disk_phi, np.float64), np.asarray(fast.disk_phi, np.float64)
    g_both = ref.disk_g is not None and fast.disk_g is not None
    orders, maps = {}, {"disk_order_mismatch": vr != vf}
    for k in range(K):
        both = hr[..., k] & hf[..., k]
        rel = np.where(both, np.abs(rf[..., k] / np.where(both, rr[..., k], 1.0) - 1.0), 0.0)
        az = np.where(both, folded_angle(pf[..., k] - pr[..., k]), 0.0)
        masks = {"all": both, "edge": both & edge, "interior": both & ~edge}
        o = {
            "hits_reference": int(hr[..., k].sum()),
            "hits_fast": int(hf[..., k].sum()),
            "hit_mismatch": int(np.sum(hr[..., k] != hf[..., k])),
            "radius_rel": {b: stats(rel[m]) for b, m in masks.items()},
            "azimuth_rad": {b: stats(az[m]) for b, m in masks.items()},
            "g_rel": None,
            "flux_reference": float(fr[k]),
            "flux_fast": float(ff[k]),
            "flux_rel": float(ff[k] / fr[k] - 1.0) if fr[k] > 0 else None,
        }
        if g_both:
            gr, gf = np.asarray(ref.disk_g, np.float64), np.asarray(fast.disk_g, np.float64)
            g = np.where(both, np.abs(gf[..., k] / np.where(both, gr[..., k], 1.0) - 1.0), 0.0)
            o["g_rel"] = {b: stats(g[m]) for b, m in masks.items()}
        orders[str(k)] = o
        maps[f"disk_radius_rel_k{k}"] = rel
    # the disk image: the pixels where either render shows the disk (the rest black in both)
    on = (vr >= 0) | (vf >= 0)
    de, image = _disk_image(ref, fast, on, delta_e)
    summary = {
        "orders": orders,
        "disk_pixels": int(on.sum()),
        "delta_e_2000": de,
        "image": image,
        "order_names": ["none"] + [f"k={k}" for k in range(K)],
        "order_confusion": cm.tolist(),
        "order_mismatch": int(cm.sum() - np.trace(cm)),
        "opacity": s.disk.opacity,
        "band_px": band,
    }
    return summary, maps


def flat_columns(summary) -> dict:
    """The CSV columns of a disk summary (`disk_compare`): per order k, disk_k<k>_ then
    hit_mismatch, radius_rel_<band>_{median,p99,max}, azimuth_<band>_{median,p99,max} (rad),
    g_rel_all_{median,p99,max}, flux_rel; disk_order_mismatch, disk_dE2000_{median,p99,max}
    and disk_{nmse,dssim}_{R,G,B} (the disk image)."""
    row = {}
    if not summary:
        return row
    for q in ("median", "p99", "max"):
        row[f"disk_dE2000_{q}"] = (summary.get("delta_e_2000") or {}).get(q)
    for metric in ("nmse", "dssim"):
        for ch, v in ((summary.get("image") or {}).get(metric) or {}).items():
            row[f"disk_{metric}_{ch}"] = v
    if summary["orders"] is None:  # a renderer without crossings: the disk image only
        return row
    row["disk_order_mismatch"] = summary["order_mismatch"]
    for k, o in summary["orders"].items():
        p = f"disk_k{k}_"
        row[p + "hit_mismatch"] = o["hit_mismatch"]
        for b in BANDS:
            for q in ("median", "p99", "max"):
                row[f"{p}radius_rel_{b}_{q}"] = o["radius_rel"][b][q]
                row[f"{p}azimuth_{b}_{q}"] = o["azimuth_rad"][b][q]
        for q in ("median", "p99", "max"):
            row[f"{p}g_rel_all_{q}"] = o["g_rel"]["all"][q] if o["g_rel"] else None
        row[p + "flux_rel"] = o["flux_rel"]
    return row
