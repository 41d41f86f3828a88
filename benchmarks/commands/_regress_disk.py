"""The gate's checks of a disk frame (issue 34, part 4; README, "Regression gate").

On a scene with a [disk] the gate checks, beside the sky's checks (`_regress.check_frame`),
the disk's summary by crossing order (`harness._disk_metrics.disk_compare`), and fails, naming
scene, order and metric, when

- the reference's crossings on the disk change at all (`hits_reference` per order): the
  reference is float64, and `--update` refuses a frame with a crossing within EDGE_MARGIN of
  the disk's edges, where another CPU might place it on the other side;
- the visible-order confusion moves by more than 2 m, or an order's hit mismatches grow by
  more than 2 m_k, m (m_k) the pixels whose visible order (whose hit at order k) differs
  between the renderer and its float64 twin on the machine that runs the gate (as the sky's
  2 n: decided by rounding; 0 for sigma-f64, whose twin is itself);
- a statistic s of |dr| / r, of the azimuth error or of g's relative error (band "all",
  per order) grows beyond base * (1 + rel) + abs + 2 r, rel as the sky's (`TOLERANCES`),
  abs = 1e-6 for all three (a float32 crossing carries ~20 rounded operations of relative
  6e-8, as the landing point does: `_regress` module docstring), r the same statistic of the
  renderer against its float64 twin (`disk_rounding`);
- |flux_rel| of an order grows beyond |base| * 1.10 + 1e-6 + 2 |r| (a sum over the order's
  pixels: rel 0.10 as for the tails, since a handful of pixels at the order's edges carry
  most of it; abs as above);
- a statistic of the disk image's CIEDE2000 grows beyond base * (1 + rel) + DE_ABS + 2 r:
  the one disk check of a renderer that returns colour only.

A renderer with no float64 twin (not a built-in) gets r = 0 and m = 0: any change fails."""

import numpy as np

from ..harness._disk_metrics import disk_compare

# abs of |dr|/r, the azimuth (rad) and g_rel: float32 rounding of ~20 operations (docstring)
DISK_ABS = 1e-6
FLUX_REL, FLUX_ABS = 0.10, 1e-6
# CIEDE2000 moves with float32 colour of relative rounding 1e-6 (20 x 6e-8) by at most
# 500 * d f(X) ~ 500 / 3 * 2e-6 = 3.3e-4 (CIELAB's a*, the steepest of L*, a*, b* for the
# cube-root segment at X, Y <= 1): rounded up to 1e-3.
DE_ABS = 1e-3
# --update refuses a frame whose reference crossing lies within this relative distance of
# r_inner or r_outer: 4x the largest bound of `reference.radius_uncertainty` on the 9,116
# rows of the disk crossing set (2.4e-7 of r, a photon-ring row).
EDGE_MARGIN = 1e-6


def disk_rounding(s, fast, f64):
    """The disk summary of a built-in renderer's render `fast` against the same configuration
    in float64, `f64` (`disk_compare` with the twin as the reference): the r and m of the
    module docstring; None where either render has no crossings."""
    if getattr(fast, "disk_radius", None) is None or getattr(f64, "disk_radius", None) is None:
        return None
    return disk_compare(s, f64, fast, 2)[0]


def near_disk_edges(s, ref) -> int:
    """Pixels of the reference render whose crossing on or off the disk lies within
    EDGE_MARGIN (relative) of r_inner or r_outer (`--update` refuses such a frame)."""
    r = np.asarray(ref.disk_radius, np.float64)
    near = np.zeros(r.shape[:-1], bool)
    for edge in (float(s.disk.r_inner), float(s.disk.r_outer)):
        with np.errstate(invalid="ignore"):
            close = np.abs(r / edge - 1.0) <= EDGE_MARGIN
        near |= np.any(close & np.isfinite(r), axis=-1)
    return int(near.sum())


def _stat_fails(where, what, base, new, tolerances, ab, rounding) -> list:
    """Statistic by statistic (tolerances' quantiles, rel each): new <= base * (1 + rel) + ab
    + 2 x rounding's same statistic."""
    out = []
    base, new, rounding = base or {}, new or {}, rounding or {}
    for q, (rel, _) in tolerances.items():
        bv, nv = base.get(q), new.get(q)
        if bv is None or nv is None:
            if (bv is None) != (nv is None):
                out.append(f"{where}: metric {what} {q} defined-ness changed: {bv} -> {nv}")
            continue
        r = rounding.get(q) or 0.0
        lim = bv * (1 + rel) + ab + 2.0 * r
        if nv > lim:
            out.append(
                f"{where}: metric {what} {q} grew from {bv:.3e} to {nv:.3e} (tolerance "
                f"{lim:.3e} = base * {1 + rel:g} + {ab:g} + 2 x rounding {r:.3e})"
            )
    return out


def check_disk(where, base, new, rounding, tolerances) -> list:
    """Failure messages of one disk frame: base and new the frames' disk summaries
    (`disk_compare`), rounding the renderer's against its float64 twin (`disk_rounding`, or
    None), tolerances the gate's {quantile: (rel, abs)} (module docstring)."""
    if (base is None) != (new is None):
        return [f"{where}: the disk summary's presence changed: {base is not None} -> "
                f"{new is not None}"]  # fmt: skip
    if base is None:
        return []
    rd = rounding or {}
    fails = _stat_fails(where, "disk dE2000", base.get("delta_e_2000"), new.get("delta_e_2000"),
                        tolerances, DE_ABS, rd.get("delta_e_2000"))  # fmt: skip
    bo, no = base.get("orders"), new.get("orders")
    if (bo is None) != (no is None):
        return fails + [f"{where}: the renderer's crossings' presence changed: {bo is not None} "
                        f"-> {no is not None}"]  # fmt: skip
    if bo is None:
        return fails
    if set(bo) != set(no):
        return fails + [f"{where}: the orders changed: {sorted(bo)} -> {sorted(no)}"]
    moved = int(np.abs(np.asarray(base["order_confusion"]) - np.asarray(new["order_confusion"]))
                .sum())  # fmt: skip
    allowed = 2 * int(rd.get("order_mismatch") or 0)
    if moved > allowed:
        fails.append(f"{where}: metric disk order confusion changed ({moved} entries moved, "
                     f"{allowed} allowed = 2 x rounding-decided orders): "
                     f"{base['order_confusion']} -> {new['order_confusion']}")  # fmt: skip
    ro = rd.get("orders") or {}
    for k in sorted(bo, key=int):
        b, n, r = bo[k], no[k], ro.get(k) or {}
        at = f"disk k={k}"
        if b["hits_reference"] != n["hits_reference"]:
            fails.append(f"{where}: metric {at} reference's crossings on the disk changed: "
                         f"{b['hits_reference']} -> {n['hits_reference']}")  # fmt: skip
        lim = b["hit_mismatch"] + 2 * int(r.get("hit_mismatch") or 0)
        if n["hit_mismatch"] > lim:
            fails.append(f"{where}: metric {at} hit mismatch grew from {b['hit_mismatch']} to "
                         f"{n['hit_mismatch']} (allowed {lim} = base + 2 x rounding-decided "
                         "hits)")  # fmt: skip
        for m, label in (("radius_rel", "|dr|/r"), ("azimuth_rad", "azimuth (rad)"),
                         ("g_rel", "g_rel")):  # fmt: skip
            bs, ns = (b.get(m) or {}).get("all"), (n.get(m) or {}).get("all")
            if (bs is None) != (ns is None):
                fails.append(f"{where}: metric {at} {label} defined-ness changed")
                continue
            fails += _stat_fails(where, f"{at} {label}", bs, ns, tolerances, DISK_ABS,
                                 (r.get(m) or {}).get("all"))  # fmt: skip
        bf, nf = b.get("flux_rel"), n.get("flux_rel")
        if (bf is None) != (nf is None):
            fails.append(f"{where}: metric {at} flux_rel defined-ness changed: {bf} -> {nf}")
        elif bf is not None:
            rf = abs(r.get("flux_rel") or 0.0)
            lim = abs(bf) * (1 + FLUX_REL) + FLUX_ABS + 2.0 * rf
            if abs(nf) > lim:
                fails.append(f"{where}: metric {at} |flux_rel| grew from {abs(bf):.3e} to "
                             f"{abs(nf):.3e} (tolerance {lim:.3e} = |base| * {1 + FLUX_REL:g} + "
                             f"{FLUX_ABS:g} + 2 x rounding {rf:.3e})")  # fmt: skip
    return fails
