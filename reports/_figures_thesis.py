"""The thesis study's figures (issue 19): §7.3's cone (Fig. 7) and the §6 trajectories' drift
(Fig. 9). Plotting only, as `_figures`, whose helpers it uses."""

import math
import os

import numpy as np

from ._figures import _error_panel, channel, plt, read_exr, render_file, save, srgb


def cone_figure(out_dir, data_dir, doc):
    """Fig. 7 (thesis §7.3): the error cone around the direction of motion. Top: each scene's
    frame (fov 60 deg, aimed along the axis of motion, ringed at the measured cone radius) for
    every configuration, the landing's error against the same configuration in float64 (the
    arithmetic alone); bottom: the cone resolved, the canonic direction's error against
    the float64 twin by angle to the axis, in units of sqrt(eps/2), with the prediction."""
    res = doc["results"]
    scenes = list(doc["scenes"])
    cfgs = list(dict.fromkeys(r["config_name"] for r in res))
    by = {(r["scene"], r["config_name"]): r for r in res}
    fig, axes = plt.subplots(
        len(scenes) + 1, len(cfgs), figsize=(2.6 * len(cfgs), 2.0 * len(scenes) + 2.4),
        squeeze=False,
    )  # fmt: skip
    for i, sname in enumerate(scenes):
        for j, c in enumerate(cfgs):
            r = by.get((sname, c))
            ax = axes[i, j]
            if r is None:
                ax.axis("off")
                continue
            m = os.path.join(data_dir, r["frame"]["map"])
            err = channel(m, "error_twin_rad")
            ok = (channel(m, "status_twin") == 0) & (channel(m, "status") == 0)
            a = r["frame"]["summary"]["error_rad"]["all"]
            vals = err[ok & (err > 0)]
            lo = max(1e-9, 0.3 * float(np.median(vals))) if vals.size else 1e-9
            hi = max(10 * lo, float(np.percentile(vals, 99.5))) if vals.size else 1.0
            _error_panel(fig, ax, err, ok, None,
                         f"{c} ({sname})\nvs reference: p99 {a['p99']:.1e} rad",
                         vmin=lo, vmax=hi)  # fmt: skip
            if j == 0:
                ax.set_ylabel(f"{sname}: vs float64 twin", fontsize=7)
            # the axis, ringed at the measured cone radius (at least 8 pixels, to stay visible
            # without hiding the cone's core)
            h, w = err.shape
            pix = math.radians(r["frame"]["fov_deg"]) / r["frame"]["height"]
            rad = max(8.0, r["cone"]["direction"]["cone_radius_rad"] / pix)
            ax.add_patch(plt.Circle((w / 2 - 0.5, h / 2 - 0.5), rad, fill=False, color="w",
                                    lw=0.6, ls="--"))  # fmt: skip
    for j, c in enumerate(cfgs):
        ax = axes[-1, j]
        for k, sname in enumerate(scenes):
            r = by.get((sname, c))
            if r is None:
                continue
            d = r["cone"]["direction"]
            x = [0.5 * (b["chi_lo"] + b["chi_hi"]) for b in d["bins"] if b["max"] is not None]
            y = [b["max"] for b in d["bins"] if b["max"] is not None]
            ax.loglog(x, y, "o-", ms=3, color=f"C{k}", label=f"{sname} (max per bin)")
        pred = by[(scenes[0], c)]["cone"]["predicted_rad"] if (scenes[0], c) in by else None
        if pred:
            ax.axhline(pred, color="k", lw=0.8, ls="--", label="sqrt(eps/2)")
        ax.set_xlabel("angle to the axis / sqrt(eps/2)", fontsize=7)
        ax.set_ylabel("direction error (rad)", fontsize=7)
        ax.set_title(f"{c}: the cone resolved", fontsize=8)
        ax.tick_params(labelsize=6)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=5)
    fig.tight_layout()
    return save(fig, out_dir, "fig7_cone")


def drift_figure(out_dir, doc):
    """Fig. 9: the §6 trajectories against the exact worldlines: |r - r_exact| and the proper
    time offset along the fall (Verlet) and the eccentric orbit (RK4), per dtau; and the
    per-pixel effect on the fall's frames (median and p99 of the landing difference)."""
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.2))
    colour = {str(dt): f"C{k}" for k, dt in enumerate(doc["dtau"])}  # one colour per dtau
    for dt, f in doc["fall"].items():
        s = f["series"]
        axes[0].semilogy(s["tau"], np.abs(s["dr"]) + 1e-17, color=colour[dt],
                         label=f"fall, verlet, dtau {dt}")  # fmt: skip
    for k, (name, per) in enumerate(doc["orbits"].items()):
        for dt, o in per.items():
            s = o["series"]
            axes[1].semilogy(s["tau"], np.abs(s["dr"]) + 1e-17, color=colour[dt],
                             ls="-" if k else ":", label=f"{name}, rk4, dtau {dt}")  # fmt: skip
    axes[0].set_title("§6.2 free fall (Verlet) from 3 R", fontsize=8)
    axes[1].set_title("§6.4 orbits (RK4, Euler/trapezoid step), one revolution", fontsize=8)
    for ax in axes[:2]:
        ax.set_xlabel("proper time tau (R)", fontsize=7)
        ax.set_ylabel("|r - r_exact| (R)", fontsize=7)
        ax.legend(fontsize=6)
        ax.grid(alpha=0.3)
    fr = [f for f in doc["frames"] if f["trajectory"] == "fall-crossing" and "median_rad" in f]
    for dt in doc["dtau"]:
        pts = sorted((f["r_exact"], f["median_rad"], f["p99_rad"]) for f in fr if f["dtau"] == dt)
        if pts:
            r, med, p99 = zip(*pts, strict=True)
            c = colour[str(dt)]
            axes[2].semilogy(r, med, "o-", ms=3, color=c, label=f"median, dtau {dt}")
            axes[2].semilogy(r, p99, "s--", ms=3, color=c, label=f"p99, dtau {dt}")
    axes[2].invert_xaxis()
    axes[2].set_xlabel("observer r (R) along the fall", fontsize=7)
    axes[2].set_ylabel("landing: integrated - exact state (rad)", fontsize=7)
    axes[2].set_title(f"what the drift does per pixel ({doc['renderer']})", fontsize=8)
    axes[2].legend(fontsize=6)
    axes[2].grid(alpha=0.3)
    fig.tight_layout()
    return save(fig, out_dir, "fig9_drift")


def shift_figure(out_dir, doc, images_dir):
    """Fig. 10 (issue 20): the fall through the horizon with the frequency shift. Top: frames
    of the fall, the reference beside each configuration (the EXR tone mapped as the PNG is,
    `diskio.tone_map`); bottom: g along the fall for three viewing directions, both renderers'
    pixels on the closed form sqrt(h_s) / (E + d_forward u_r), and their relative error."""
    import diskio

    frames = doc["frames"]
    pick = [f for f in frames if f["r"] in (1.2, 0.8)] or frames[:2]
    names = ["reference", *doc["configs"]]
    fig = plt.figure(figsize=(3.0 * max(len(names), 3), 2.0 * len(pick) + 3.2))
    grid = fig.add_gridspec(
        len(pick) + 1, max(len(names), 2), height_ratios=[1] * len(pick) + [1.6]
    )
    refused = {(r["frame"], r["config"]): r["refused"] for r in doc["rows"] if r["refused"]}
    for i, f in enumerate(pick):
        for j, n in enumerate(names):
            ax = fig.add_subplot(grid[i, j])
            ax.set_xticks([])
            ax.set_yticks([])
            path = render_file(images_dir, n, f["file_stem"])
            if (f["frame"], n) in refused or not os.path.isfile(path):
                ax.text(0.5, 0.5, "refused" if (f["frame"], n) in refused else "missing",
                        ha="center", va="center", fontsize=8)  # fmt: skip
            else:
                px, _ = read_exr(path)
                ax.imshow(srgb(diskio.tone_map(px[..., :3])), interpolation="nearest")
            ax.set_title(f"{n}, r = {f['r']:g} R", fontsize=8)
    half = max(len(names), 2) // 2
    ax_g = fig.add_subplot(grid[-1, :half])
    ax_e = fig.add_subplot(grid[-1, half:])
    marks = {"reference": "o", **{c: m for c, m in zip(doc["configs"], "sx^vd", strict=False)}}
    for k, (label, t) in enumerate(doc["trajectory"].items()):
        c = f"C{k}"
        r = np.asarray(t["r"])
        # the closed form where the pixel sees the sky (it diverges where E + d_f u_r -> 0,
        # which the hole covers)
        seen = r[[x is not None for x in t["reference"]]]
        lo, hi = (seen.min(), seen.max()) if seen.size else (np.inf, -np.inf)
        rr, gc = (np.asarray(t["closed_form_curve"][key]) for key in ("r", "g"))
        gc = np.where((rr >= lo - 0.05) & (rr <= hi + 0.1) & (gc > 0), gc, np.nan)
        ax_g.semilogy(rr, gc, color=c, lw=1, label=f"closed form, {label}")
        for n in names:
            v = np.array([np.nan if x is None else x for x in t[n]], float)
            ax_g.semilogy(r, v, marks[n], color=c, ms=3, mfc="none")
            rel = np.abs(v / np.asarray(t["closed_form"]) - 1.0)
            ax_e.semilogy(r, np.maximum(rel, 1e-17), marks[n], color=c, ms=3, mfc="none",
                          label=f"{n}, {label}")  # fmt: skip
    for ax in (ax_g, ax_e):
        ax.axvline(1.0, color="k", lw=0.6, ls=":")
        ax.invert_xaxis()
        ax.set_xlabel("observer r (R) along the fall from rest at 3 R (horizon dotted)",
                      fontsize=7)  # fmt: skip
        ax.grid(alpha=0.3)
    ax_g.set_ylabel("g = nu_obs / nu_emit", fontsize=7)
    ax_g.legend(fontsize=6)
    ax_e.set_ylabel("|g / closed form - 1|", fontsize=7)
    ax_e.legend(fontsize=5, ncol=2)
    ax_g.set_title("g along the fall (one pixel per direction; markers: renderers)", fontsize=8)
    ax_e.set_title("relative error against the closed form (1e-17: exact)", fontsize=8)
    fig.tight_layout()
    return save(fig, out_dir, "fig10_shift")


def antialias_figure(out_dir, doc, images_dir):
    """Fig. 11 (issue 21): a star field's aliasing. Top, per trajectory: the middle frame's
    pixel truth and each method (tone mapped, `diskio.tone_map`); bottom: each method's NMSE
    and flicker against its frame time at the timing size (a Pareto plot: lower left is
    better), one marker per trajectory."""
    import diskio

    methods = doc["methods"]
    names = list(doc["trajectories"])
    cols = ["truth", *methods]
    fig = plt.figure(figsize=(2.4 * len(cols), 1.7 * len(names) + 3.0))
    grid = fig.add_gridspec(len(names) + 1, len(cols), height_ratios=[1] * len(names) + [1.8])
    for i, t in enumerate(names):
        for j, m in enumerate(cols):
            ax = fig.add_subplot(grid[i, j])
            ax.set_xticks([])
            ax.set_yticks([])
            path = os.path.join(images_dir, t, f"{m}.exr")
            if os.path.isfile(path):
                px, _ = read_exr(path)
                ax.imshow(srgb(diskio.tone_map(px[..., :3])), interpolation="nearest")
            else:
                ax.text(0.5, 0.5, "missing", ha="center", va="center", fontsize=8)
            label = f"truth ({doc['spp']} spp)" if m == "truth" else m
            ax.set_title(f"{t}: {label}", fontsize=8)
    half = len(cols) // 2
    panels = [(fig.add_subplot(grid[-1, :half]), "nmse_mean", "NMSE (linear, mean of frames)"),
              (fig.add_subplot(grid[-1, half:]), "flicker", "flicker (share of the change "
               "that is not the truth's)")]  # fmt: skip
    marks = dict(zip(names, "os^v", strict=False))
    for ax, key, label in panels:
        for k, m in enumerate(methods):
            for t in names:
                v = doc["trajectories"][t]["methods"][m]
                ms = v.get("timing", {}).get("frame_ms")
                y = v["summary"].get(key)
                if ms is None or y is None:
                    continue
                ax.loglog(ms, y, marks[t], color=f"C{k}", ms=6, mfc="none",
                          label=f"{m}, {t}")  # fmt: skip
        if key == "flicker":
            for t in names:
                floor = doc["trajectories"][t]["methods"][methods[0]]["summary"][
                    "truth_noise_floor"
                ]
                if floor:
                    ax.axhline(floor, color="k", lw=0.6, ls=":")
        from matplotlib.ticker import FormatStrFormatter, FuncFormatter

        def minor(v, _):  # label 2, 3 and 5 times a decade only
            m = round(v / 10 ** math.floor(math.log10(v))) if v > 0 else 0
            return f"{v:g}" if m in (2, 3, 5) else ""

        for axis in (ax.xaxis, ax.yaxis):  # plain numbers, not matplotlib's "2x10^0"
            axis.set_major_formatter(FormatStrFormatter("%g"))
            axis.set_minor_formatter(FuncFormatter(minor))
        ax.tick_params(which="both", labelsize=6)
        ax.set_xlabel("frame time (ms) at " + _timing_size(doc), fontsize=7)
        ax.set_ylabel(label, fontsize=7)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=5, ncol=2)
    panels[1][0].set_title("dotted: the truth's own sampling noise", fontsize=7)
    fig.tight_layout()
    return save(fig, out_dir, "fig11_antialias")


def _timing_size(doc):
    for t in doc["trajectories"].values():
        for v in t["methods"].values():
            if "timing" in v:
                return "x".join(map(str, v["timing"]["size"]))
    return "?"
