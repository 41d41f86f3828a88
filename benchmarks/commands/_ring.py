"""`ring [--config C]... [--renderer M:O]... [--width N]`: the photon ring measured (issue 34,
part 2). docs/physics.md §21.

1. **GHW's bands** (Gralla, Holz & Wald 2019, face-on, far, a disk reaching the horizon): the
   edges in b where n(b) = phi_total / 2 pi crosses 1/4, 3/4 and 5/4 (`reference.ghw_bands`)
   beside the paper's published values (their Fig. 2: 2.848, 5.015, 5.188, 5.228, 6.168 M),
   the lensing ring's (3/4 < n < 5/4) and photon ring's (n > 5/4) widths and their ratio.
2. **Each renderer's images by order** on the catalogue's far views, face-on (disk/face-on)
   and inclined (disk/inclined-60): along radial cuts from the image's centre (`CUTS`: one
   camera row or column through the centre, WIDTH pixels; a second, narrower cut around the
   critical impact parameter b_c for the rings), the width in b of the pixels where crossing
   k lies on the disk (each pixel's b from the reference's impact parameter, widths summed as
   |db| per pixel), and the ratio of successive orders' widths; over the view's whole frame, each
   order's flux (`_disk_metrics.order_flux` times each pixel's solid angle: order 0 over the
   view's frame at --size, the rings over a RING_SIZE^2 frame zoomed on b <= B_RING) and the
   ratio of successive orders' flux (the lensing ring's brightness against the direct
   image's is k = 1 over k = 0).
3. **The Lyapunov limit**: the ratios of successive orders tend to e^(-gamma), gamma = pi the
   Lyapunov exponent of Schwarzschild's photon orbit per half orbit (each further crossing is
   half an orbit more), e^-pi = 0.0432.

Writes ring.json and ring.csv (one row per view, renderer and order)."""

import functools
import math
import sys

import numpy as np

import reference

from .. import renderers
from ..harness import _catalogue as cat
from ..harness._disk_metrics import order_flux
from ..harness._output import write_results

VIEWS = ("face-on", "inclined-60")
# the radial cuts per view: along the image's horizontal axis (the disk's major axis: its
# crossings are at phi_0 = pi / 2 as seen face-on, so the widths there do not depend on the
# inclination) and, inclined, along the vertical one above and below the centre (the far
# side's images, lensed over the hole, and the near side's)
CUTS = {"face-on": ("major",), "inclined-60": ("major", "minor, far side", "minor, near side")}
# GHW 2019's band edges in M (their Fig. 2 and text), for a disk reaching the horizon
GHW_PUBLISHED_M = {"n=1/4": 2.848, "n=3/4 below b_c": 5.015, "n=5/4 below b_c": 5.188,
                   "n=5/4 above b_c": 5.228, "n=3/4 above b_c": 6.168}  # fmt: skip
LYAPUNOV = math.exp(-math.pi)  # successive orders' ratio in the limit (gamma = pi)
B_WIDE = 22.0  # R: the wide cut reaches past the disk's outer edge's image (20 R)
B_NARROW = (2.3, 3.3)  # R: the narrow cut around b_c = 2.598 R, where the rings lie
B_RING = 3.6  # R: the half-height of the frame zoomed on the rings (their flux)


def ghw_table() -> dict:
    """GHW's band edges (M) computed and published, and the rings' widths (M)."""
    e = {k: 2.0 * v for k, v in reference.ghw_bands().items()}  # R = 2 M
    lensing = (e["n=5/4 below b_c"] - e["n=3/4 below b_c"]) + (
        e["n=3/4 above b_c"] - e["n=5/4 above b_c"]
    )
    photon = e["n=5/4 above b_c"] - e["n=5/4 below b_c"]
    pub = GHW_PUBLISHED_M
    lensing_pub = (pub["n=5/4 below b_c"] - pub["n=3/4 below b_c"]) + (
        pub["n=3/4 above b_c"] - pub["n=5/4 above b_c"]
    )
    photon_pub = pub["n=5/4 above b_c"] - pub["n=5/4 below b_c"]
    return {
        "edges_M": {k: e[k] for k in pub},
        "edges_published_M": pub,
        "b_c_M": e["b_c"],
        "lensing_ring_width_M": lensing,
        "photon_ring_width_M": photon,
        "photon_over_lensing": photon / lensing,
        "published": {
            "lensing_ring_width_M": lensing_pub,
            "photon_ring_width_M": photon_pub,
            "photon_over_lensing": photon_pub / lensing_pub,
        },  # fmt: skip
        "lyapunov_limit": LYAPUNOV,
    }


def _alpha(b, r):
    """The viewing angle (rad) from the centre of a static observer at r of impact parameter
    b: sin(alpha) = b sqrt(h) / r (clipped at pi / 2)."""
    return math.asin(min(1.0, b * math.sqrt(1.0 - 1.0 / r) / r))


@functools.cache
def _cut_truth(view, b_lo, b_hi, width, cut):
    """(the cut's scene, the reference's render of it), once per cut for every renderer."""
    s = _cut(view, b_lo, b_hi, width, cut)
    return s, reference.render(s)


def _cut(view, b_lo, b_hi, width, cut="major"):
    """The view's scene as one camera row (or column) along a radial line, its pixels spanning
    impact parameters ~[b_lo, b_hi] (R): yaw (pitch, up for the far side and down for the
    near one) to the cut's middle, the line's extent its width (a camera of height 1: the
    pixel's angle is fov; of width 1: fov is the line's)."""
    e = cat.load(f"disk/{view}", disk=True)
    data = dict(e.data[0])
    r = float(data["observer"]["r"])
    a_lo, a_hi = (_alpha(b, r) for b in (b_lo, b_hi))
    mid, half = 0.5 * (a_lo + a_hi), 0.5 * (a_hi - a_lo)
    if cut == "major":
        fov = 2.0 * math.atan(math.tan(half) / width)  # tan(fov/2) = tan(half) / W, H = 1
        data["camera"] = {"width": width, "height": 1, "fov_deg": math.degrees(fov),
                          "yaw_deg": math.degrees(mid)}  # fmt: skip
    else:
        sign = 1.0 if cut == "minor, far side" else -1.0
        data["camera"] = {"width": 1, "height": width, "fov_deg": math.degrees(2.0 * half),
                          "pitch_deg": sign * math.degrees(mid)}  # fmt: skip
    import scene as sc

    return sc.from_dict(data, name=f"{view}-cut")


def _widths(b, hit) -> list:
    """Per order, the width in b (R) of the cut's pixels on the disk: |db| per pixel."""
    db = np.abs(np.gradient(b))
    return [float(np.sum(db[hit[:, k]])) for k in range(hit.shape[1])]


def measure(view, rend, width, frame_size, ring_size) -> dict | str:
    """One renderer's images by order on one view (rend None: the reference's): widths (the
    wide cut for k = 0, the narrow one for k >= 1), successive ratios, flux per order and
    successive ratios; the reason (str) when the renderer declines, "ERROR ..." when it
    fails."""
    widths = {}
    for cut in CUTS[view]:
        out = {}
        for label, (lo, hi) in (("wide", (0.0, B_WIDE)), ("narrow", B_NARROW)):
            s, ref = _cut_truth(view, lo, hi, width, cut)
            b = np.asarray(ref.impact, np.float64).ravel()
            if rend is None:
                res = ref
            else:
                res, refused, error = renderers.render_frame(rend, s)
                if res is None:
                    return refused or f"ERROR {error}"
                if res.disk_radius is None:
                    return "the renderer returned no crossings"
            hit = np.asarray(res.disk_hit, bool)
            out[label] = _widths(b, hit.reshape(-1, hit.shape[-1]))
        widths[cut] = [out["wide"][0]] + out["narrow"][1:]
    # flux: order 0 over the view's frame, the rings over a frame zoomed on them (b <= B_RING),
    # each pixel's luminance times its solid angle (a pinhole near its axis: (2 tan(fov/2) /
    # H)^2 sr), so that the two frames add up
    flux = None
    for label, s in (("view", _frame(view, frame_size, None)),
                     ("rings", _frame(view, (ring_size, ring_size), B_RING))):  # fmt: skip
        if rend is None:
            res = reference.render(s)
        else:
            res, refused, error = renderers.render_frame(rend, s)
            if res is None:
                return refused or f"ERROR {error}"
        pix = (2.0 * math.tan(math.radians(float(s.camera.fov_deg)) / 2) / s.camera.height) ** 2
        f = order_flux(s, res) * pix
        flux = [float(f[0])] if label == "view" else flux + [float(v) for v in f[1:]]
    ratio = lambda v: [v[k] / v[k - 1] if v[k - 1] > 0 else None  # noqa: E731
                       for k in range(1, len(v))]  # fmt: skip
    return {"width_b_R": widths, "width_ratio": {c: ratio(w) for c, w in widths.items()},
            "flux_sr": flux,
            "flux_ratio": ratio(flux),
            "lensing_ring_over_direct": flux[1] / flux[0] if flux[0] > 0 else None}  # fmt: skip


def _frame(view, size, b_max):
    """The view's frame at size (w, h); with b_max, zoomed so that its half-height reaches
    impact parameter b_max (R)."""
    import scene as sc

    e = cat.load(f"disk/{view}", width=size[0], height=size[1], disk=True)
    if b_max is None:
        return e.frames[0]
    data = dict(e.data[0])
    half = _alpha(b_max, float(data["observer"]["r"]))
    data["camera"] = dict(data["camera"], fov_deg=math.degrees(2.0 * half))
    return sc.from_dict(data, name=f"{view}-rings")


def run(args) -> int:
    from ..harness._compare import fmt

    if args.width < 64:
        raise ValueError(f"--width must be >= 64 pixels (the cut's resolution), got {args.width}.")
    names = list(args.config or []) + list(args.renderer or [])
    rends = {"reference": None, **renderers.resolve(names, args.set)}
    ghw = ghw_table()
    doc = {"ghw": ghw, "views": {}, "width": args.width, "frame": list(args.size),
           "ring_frame": args.ring_size, "lyapunov_limit": LYAPUNOV}  # fmt: skip
    rows = []
    print("GHW 2019 (face-on, far, a disk reaching the horizon), b in M: computed (published)")
    for k, v in ghw["edges_M"].items():
        print(f"  {k:18s} {v:.4f} ({ghw['edges_published_M'][k]})")
    pub = ghw["published"]
    print(f"  lensing ring width {ghw['lensing_ring_width_M']:.4f} M "
          f"({pub['lensing_ring_width_M']:.3f}), photon ring {ghw['photon_ring_width_M']:.4f} M "
          f"({pub['photon_ring_width_M']:.3f}), ratio {ghw['photon_over_lensing']:.4f} "
          f"({pub['photon_over_lensing']:.4f}); Lyapunov limit e^-pi = {LYAPUNOV:.4f}")  # fmt: skip
    print("view          renderer        k     flux_sr   flux_ratio  width_b_R (ratio) per cut: "
          + "; ".join(f"{v}: {', '.join(c)}" for v, c in CUTS.items()))  # fmt: skip
    for view in VIEWS:
        doc["views"][view] = {}
        for name, rend in rends.items():
            got = measure(view, rend, args.width, args.size, args.ring_size)
            doc["views"][view][name] = got
            if isinstance(got, str):
                why = got if got.startswith("ERROR") else f"not supported, {got}"
                print(f"{view:13s} {name:14s} {why}")
                rows.append({"view": view, "renderer": name, "refused": got})
                continue
            for k in range(len(got["flux_sr"])):
                fr = got["flux_ratio"][k - 1] if k else None
                row = {"view": view, "renderer": name, "k": k, "flux_sr": got["flux_sr"][k],
                       "flux_ratio": fr, "lyapunov_limit": LYAPUNOV if k else None}  # fmt: skip
                cells = []
                for cut, w in got["width_b_R"].items():
                    wr = got["width_ratio"][cut][k - 1] if k else None
                    key = cut.replace(", ", "_").replace(" ", "_")
                    row[f"width_b_R_{key}"], row[f"width_ratio_{key}"] = w[k], wr
                    cells.append(f"{fmt(w[k])} ({fmt(wr)})")
                rows.append(row)
                print(f"{view:13s} {name:14s} {k:2d}  {fmt(got['flux_sr'][k]):>10s}  "
                      f"{fmt(fr):>11s}  " + "  ".join(cells))  # fmt: skip
    write_results(args.out, "ring", doc, rows, say=False)
    print(f"wrote {args.out}/ring.json, ring.csv")
    failed = [(v, n) for v, d in doc["views"].items() for n, g in d.items()
              if isinstance(g, str) and g.startswith("ERROR")]  # fmt: skip
    for v, n in failed:
        print(f"ring: {n} failed on {v}", file=sys.stderr)
    return 1 if failed else 0
