"""The report's sections of the thesis study, the frequency shift and antialiasing (Fig. 7,
9, 10, 11) and the disk's published truths (Fig. 12, 13): each takes a command's result,
draws its figure (`_figures_thesis`; the reference's commands draw their own, copied here)
and writes its table."""

import os
import shutil

import numpy as np

from ._tables import _data, table


def fig7_cone(F, figs_dir, tab_dir, dat_dir, cone, cone_dir, sections):
    """Fig. 7: §7.3's artifact, on frames with the direction of motion in view (`cone`)."""
    from . import _figures_thesis as FT

    figures = FT.cone_figure(figs_dir, cone_dir, cone)
    rows = []
    for r in cone["results"]:
        d, a = r["cone"]["direction"], r["frame"]["summary"]["error_rad"]["all"]
        pred = r["cone"]["predicted_rad"]
        rows.append([r["scene"], r["config_name"], r["config"]["arithmetic"], r["config"]["dtype"],
                     pred, d["peak"], d["peak"] / pred if d["peak"] else None,
                     d["cone_radius_rad"], a["median"], a["p99"], a["max"],
                     r["frame"]["summary"]["misclassified"]])  # fmt: skip
    md = table(
        tab_dir,
        "cone",
        ["scene", "renderer", "arithmetic", "dtype", "sqrt(eps/2) rad", "peak rad",
         "peak / sqrt(eps/2)", "cone radius rad", "frame median", "frame p99", "frame max",
         "misclassified"],
        rows,
        "§7.3's cone: the canonic direction's peak error at the axis of motion against "
        "sqrt(eps/2), the cone's radius, and the frame as seen against the reference",
    )  # fmt: skip
    _data(dat_dir, "fig7_cone", {"rows": rows})
    caption = (
        "Thesis §7.3, 'a visual artifact in the movement direction': frames aimed along the "
        "direction of motion of a fast orbit (ahead) and a fast radial fall (behind; ahead lies "
        "the shadow), the cross marking the axis. The polar arithmetic of thesis-gpu puts a "
        "cone of error there, peaking at sqrt(eps/2) times the aberration's magnification; the "
        "port ('thesis', vector form) has none ahead, and behind shares the centre frame's cone "
        "through its own arccos(psi). Bottom: the cone resolved against the float64 twin.\n\n" + md
    )
    sections.append(("Fig. 7: the error cone around the direction of motion (thesis §7.3)",
                     "fig7_cone", caption))  # fmt: skip
    return figures


def fig9_drift(F, figs_dir, tab_dir, dat_dir, drift, sections):
    """Fig. 9: the §6 trajectories' drift (`drift`) and what it does per pixel."""
    from . import _figures_thesis as FT

    figures = FT.drift_figure(figs_dir, drift)
    cols = ["max_abs_dr", "max_abs_dphi", "max_abs_dv", "max_abs_dtau", "max_abs_dE"]
    rows = [[r["trajectory"], r["integrator"], r["dtau"], r["frames"]] + [r.get(c) for c in cols]
            for r in drift["rows"]]  # fmt: skip
    md = table(
        tab_dir, "drift",
        ["trajectory", "integrator", "dtau (R)", "frames", "max |dr| (R)", "max |dphi| (rad)",
         "max |dr/dtau|", "max |dtau| (R)", "max |dE|"],
        rows,
        "The §6 integrators against the exact worldlines (one revolution for the orbits, to the "
        "catalogue's last frame for the fall)",
    )  # fmt: skip
    _data(dat_dir, "fig9_drift", {"rows": rows, "frames": drift["frames"]})
    sections.append(("Fig. 9: the §6 trajectories' drift and its effect per pixel", "fig9_drift",
                     md))  # fmt: skip
    return figures


def fig10_shift(figs_dir, tab_dir, dat_dir, shift, shift_dir, sections):
    """Fig. 10: the frequency shift along the fall (`shift`): frames and g(r)."""
    from . import _figures_thesis as FT

    figures = FT.shift_figure(figs_dir, shift, os.path.join(shift_dir, "images"))
    cols = ["g_min", "g_max", "g_rel_median", "g_rel_p99", "g_rel_max", "dE2000_p99",
            "misclassified"]  # fmt: skip
    rows = [[r["frame"], r["r"], r["config"]]
            + (["refused"] + [None] * (len(cols) - 1) if r["refused"] else [r[c] for c in cols])
            for r in shift["rows"]]  # fmt: skip
    md = table(
        tab_dir, "shift",
        ["frame", "r (R)", "renderer", "g min", "g max", "g rel. err. median", "p99", "max",
         "CIEDE2000 p99", "misclassified"],
        rows,
        "The fall through the horizon with the frequency shift: g's relative error against the "
        "reference and CIEDE2000 of the shifted renders",
    )  # fmt: skip
    _data(dat_dir, "fig10_shift", {"rows": rows, "trajectory": shift["trajectory"]})
    sections.append(("Fig. 10: the fall through the horizon with the frequency shift",
                     "fig10_shift", md))  # fmt: skip
    return figures


def fig11_antialias(figs_dir, tab_dir, dat_dir, aa, aa_dir, sections):
    """Fig. 11: a star field's aliasing and flicker (`antialias`)."""
    from . import _figures_thesis as FT

    figures = FT.antialias_figure(figs_dir, aa, os.path.join(aa_dir, "images"))
    rows = []
    for t, v in aa["trajectories"].items():
        for m in aa["methods"]:
            x = v["methods"][m]
            sm, tm = x["summary"], x.get("timing", {})
            rows.append([t, m, sm["dE2000_p99_mean"], sm["dE2000_lit_median_mean"],
                         sm["nmse_mean"], sm["flicker"], sm["variation_ratio"],
                         sm["truth_noise_floor"], tm.get("frame_ms")])  # fmt: skip
    md = table(
        tab_dir, "antialias",
        ["trajectory", "method", "CIEDE2000 p99", "CIEDE2000 lit median", "NMSE", "flicker",
         "variation ratio", "truth noise floor", "frame ms"],
        rows,
        f"A star field along the fall and the orbit against the pixel truth ({aa['spp']} spp): "
        "colour error per frame (mean over frames), flicker over the trajectory, frame time",
    )  # fmt: skip
    mag = []
    for t, v in aa["trajectories"].items():
        for band in ("all", "edge", "interior"):
            med = [f[band]["median"] for f in v["magnification"] if f[band]["median"] is not None]
            p99 = [f[band]["p99"] for f in v["magnification"] if f[band]["p99"] is not None]
            mag.append([t, band, float(np.median(med)) if med else None,
                        max(p99) if p99 else None,
                        sum(f["parity_mismatch"] for f in v["magnification"])])  # fmt: skip
    md += "\n\n" + table(
        tab_dir, "antialias_magnification",
        ["trajectory", "band", "median |mu/mu_ref - 1| (median of frames)", "p99 (worst frame)",
         "parity mismatches"],
        mag,
        "The footprint's magnification against the reference's, by band",
    )  # fmt: skip
    _data(dat_dir, "fig11_antialias", {"rows": rows, "magnification": mag})
    sections.append(("Fig. 11: a star field's aliasing and flicker along the fall and the orbit",
                     "fig11_antialias", md))  # fmt: skip
    return figures


def _copy_figure(src_dir, stem, figs_dir, name):
    for ext in ("pdf", "png"):
        shutil.copyfile(os.path.join(src_dir, f"{stem}.{ext}"),
                        os.path.join(figs_dir, f"{name}.{ext}"))  # fmt: skip
    return [f"{name}.pdf", f"{name}.png"]


def fig12_bands(figs_dir, tab_dir, dat_dir, bands, bands_dir, sections):
    """Fig. 12: GHW 2019's bands of a face-on far observer (`python -m reference bands`)."""
    figures = _copy_figure(bands_dir, "bands", figs_dir, "fig12_bands")
    rows = [[r["meaning"], r["b_over_M"], r["ghw2019_b_over_M"]] for r in bands["rows"]]
    md = table(
        tab_dir, "bands", ["edge", "b / M (here)", "b / M (GHW 2019)"], rows,
        "The bands of a face-on far observer's image in b (Gralla, Holz & Wald 2019): where "
        "n = phi_total / 2 pi crosses 1/4, 3/4 and 5/4, to float64's resolution",
    )  # fmt: skip
    _data(dat_dir, "fig12_bands", {"rows": rows})
    sections.append(("Fig. 12: the direct image, lensing ring and photon ring in b (GHW 2019)",
                     "fig12_bands", md))  # fmt: skip
    return figures


def fig13_luminet(figs_dir, tab_dir, dat_dir, lum, lum_dir, sections):
    """Fig. 13: Luminet 1979's isoradials beside the reference's (`python -m reference
    luminet`)."""
    figures = _copy_figure(lum_dir, "luminet", figs_dir, "fig13_luminet")
    rows = [[r["image"], r["r_over_M"], r["angles"], r["compared"], r["max_abs_db_over_M"]]
            for r in lum["rows"]]  # fmt: skip
    md = table(
        tab_dir, "luminet",
        ["image", "r / M", "image angles", "compared with Luminet", "max |db| / M"], rows,
        f"Luminet 1979's isoradials at {lum['inclination_deg']:g} deg: the image radius b of "
        "each circle by the reference and by Luminet's eq. 13 (where b > b_c: his form needs a "
        "periastron)",
    )  # fmt: skip
    _data(dat_dir, "fig13_luminet", {"rows": rows})
    sections.append(("Fig. 13: Luminet 1979's isoradials beside the reference's",
                     "fig13_luminet", md))  # fmt: skip
    return figures
