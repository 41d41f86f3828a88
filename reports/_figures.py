"""Figures from the harness's results. Plotting only: every number comes from a harness JSON
or EXR; nothing here computes physics. Deterministic (Agg, no timestamps in PDF or PNG),
labelled with units, colour-blind-safe (viridis / cividis, Okabe-Ito for categories)."""

import io
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import diskio  # noqa: E402

OKABE_ITO = ["#0072B2", "#E69F00", "#009E73", "#D55E00", "#CC79A7", "#56B4E9", "#F0E442", "#000000"]
STATUS_RGB = np.array(list(diskio.STATUS_COLOURS.values()))  # the renders' status legend
PDF_META = {"CreationDate": None, "ModDate": None, "Producer": None, "Creator": None}
PNG_META = {"Software": None}

plt.rcParams.update(
    {
        "figure.dpi": 100,
        "savefig.dpi": 150,
        "font.size": 9,
        "axes.prop_cycle": plt.cycler(color=OKABE_ITO),
        "image.cmap": "viridis",
    }
)


def save(fig, out_dir, stem) -> list:
    """PDF (print) and PNG (page) of a figure, written atomically; returns both paths."""
    paths = []
    for ext, meta in (("pdf", PDF_META), ("png", PNG_META)):
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, metadata=meta, bbox_inches="tight")
        paths.append(os.path.join(out_dir, f"{stem}.{ext}"))
        diskio.write_bytes(paths[-1], buf.getvalue())
    plt.close(fig)
    return paths


def render_file(images, renderer, stem, name="image.exr"):
    """A file of one render written by the harness (`diskio.write_render`):
    <images>/<renderer>/<frame stem>/<name>."""
    return os.path.join(images, renderer, stem, name)


def read_exr(path):
    """(h, w, c) float32 pixels and channel names (`diskio.read_image`)."""
    px, names, _ = diskio.read_image(path)
    return px, names


def channel(path, name):
    px, names = read_exr(path)
    return px[..., names.index(name)]


def srgb(linear):
    """Linear RGB -> display sRGB in [0, 1] (`diskio.srgb_encode`, colour-science)."""
    return np.clip(diskio.srgb_encode(linear), 0, 1)


def _img(ax, rgb, title):
    ax.imshow(rgb, interpolation="nearest")
    ax.set_title(title, fontsize=8)
    ax.set_xticks([])
    ax.set_yticks([])


def _error_panel(fig, ax, err, mask, pixel_rad, title, vmin=1e-8, vmax=np.pi):
    """log10 angular error heatmap; colour bar in rad, with a second axis in pixels (none
    when pixel_rad is None)."""
    from matplotlib.colors import LogNorm

    e = np.where(mask, np.clip(err, vmin, vmax), np.nan)
    cmap = plt.get_cmap("cividis").with_extremes(bad="0.85")  # grey: not SPHERE in both
    im = ax.imshow(e, norm=LogNorm(vmin=vmin, vmax=vmax), cmap=cmap, interpolation="nearest")
    ax.set_title(title, fontsize=8)
    ax.set_xticks([])
    ax.set_yticks([])
    cb = fig.colorbar(im, ax=ax, fraction=0.046, pad=0.16)
    cb.set_label("error (rad)", fontsize=7)
    cb.ax.tick_params(labelsize=6)
    if pixel_rad is None:
        return im
    px = cb.ax.secondary_yaxis("left", functions=(lambda v: v / pixel_rad, lambda p: p * pixel_rad))
    px.set_ylabel("pixels", fontsize=7)
    px.tick_params(labelsize=6)
    return im


MISCLASSIFIED_RGB = np.array([0.84, 0.37, 0.0])  # Okabe-Ito vermillion


def confusion_overlay(ref_status, fast_status):
    """The reference's status colours, washed out toward white, with every misclassified
    pixel in solid vermillion, so that disagreements stand out at any size."""
    s_ref = ref_status.astype(int)
    s_fast = fast_status.astype(int)
    rgb = 0.45 * STATUS_RGB[s_ref] + 0.55
    rgb[s_ref != s_fast] = MISCLASSIFIED_RGB
    return np.clip(rgb, 0, 1)


def scene_figure(out_dir, stem, frame, rows, images, pixel_rad):
    """Fig. 3 for one frame: per configuration row, reference render, fast render, error
    heatmap and status-confusion overlay. rows: [(config, images dir of it, summary)]."""
    ref_rgb = srgb(read_exr(render_file(images, "reference", frame))[0])
    ref_st = channel(render_file(images, "reference", frame, "status.exr"), "status")
    fig, axes = plt.subplots(len(rows), 4, figsize=(12.5, 1.9 * len(rows) + 0.4), squeeze=False)
    for i, (cfg, err_path, summary) in enumerate(rows):
        ax = axes[i]
        _img(ax[0], ref_rgb, "reference")
        fp = render_file(images, cfg, frame)
        if summary is None or not os.path.isfile(fp):
            for a in ax[1:]:
                a.axis("off")
            ax[1].text(
                0.0,
                0.5,
                f"{cfg}: not supported or failed (see the catalogue table)",
                fontsize=8,
                transform=ax[1].transAxes,
            )
            continue
        _img(ax[1], srgb(read_exr(fp)[0]), cfg)
        fst = channel(render_file(images, cfg, frame, "status.exr"), "status")
        err = channel(err_path, "error_rad")
        both = (ref_st == 0) & (fst == 0)
        a = summary["error_rad"]["all"]
        med = "-" if a["median"] is None else f"{a['median']:.1e}"
        _error_panel(fig, ax[2], err, both, pixel_rad, f"landing error, median {med} rad")
        _img(
            ax[3],
            confusion_overlay(ref_st, fst),
            f"status: {summary['misclassified']} misclassified",
        )
    fig.suptitle(frame, fontsize=9)
    return save(fig, out_dir, stem)


def geodesics_figure(out_dir, doc):
    """Fig. 1 (thesis Fig. 4.2): |u_scheme - u_exact| along each ray."""
    rays = doc["rays"]
    fig, axes = plt.subplots(
        1, len(rays), figsize=(3.0 * len(rays), 2.8), squeeze=False, sharey=True
    )
    for ax, ray in zip(axes[0], rays, strict=True):
        for k, (label, e) in enumerate(ray["error"].items()):
            err = np.maximum(np.asarray(e["abs_error_u"]), 1e-17)
            ax.semilogy(np.asarray(e["phi"]) / np.pi, err, label=label, color=OKABE_ITO[k], lw=1)
        ax.set_title(f"psi = {ray['psi_deg']:g} deg (ends: {ray['ends']})", fontsize=8)
        ax.set_xlabel("phi / pi")
        ax.set_ylim(1e-17, 1e-2)
    axes[0][0].set_ylabel("|u - u_exact| (1/R)")
    axes[0][-1].legend(fontsize=7)
    fig.suptitle(
        f"orbit equation (4.1) from the canonic observer at r = {doc['r_obs']:g} R; "
        f"truth: {doc['truth']}",
        fontsize=8,
    )
    return save(fig, out_dir, "fig1_geodesics")


def crossing_figure(out_dir, images, maps, frame, results, pixel_rad):
    """Fig. 2 (thesis Fig. 4.3): linear against Newton crossing, renders and error maps."""
    fig, axes = plt.subplots(2, 2, figsize=(8, 4.6))
    ref_st = channel(render_file(images, "reference", frame, "status.exr"), "status")
    for j, cfg in enumerate(("thesis-linear", "thesis")):
        _img(
            axes[0, j],
            srgb(read_exr(render_file(images, cfg, frame))[0]),
            f"{cfg} ({'linear' if j == 0 else 'Newton'} crossing)",
        )
        fst = channel(render_file(images, cfg, frame, "status.exr"), "status")
        a = results[cfg]["summary"]["error_rad"]["all"]
        _error_panel(
            fig,
            axes[1, j],
            channel(os.path.join(maps, cfg, f"{frame}.exr"), "error_rad"),
            (ref_st == 0) & (fst == 0),
            pixel_rad,
            f"error: median {a['median']:.1e}, p99 {a['p99']:.1e} rad",
        )
    return save(fig, out_dir, "fig2_crossing")


def cdf_figure(out_dir, curves, title):
    """Fig. 4: empirical CDF of the per-pixel error, one curve per configuration.
    curves: {config: sorted errors}."""
    fig, ax = plt.subplots(figsize=(5.5, 3.4))
    for k, (cfg, e) in enumerate(curves.items()):
        e = np.maximum(np.sort(e), 1e-17)
        ax.semilogx(
            e,
            np.arange(1, e.size + 1) / e.size,
            label=cfg,
            color=OKABE_ITO[k % len(OKABE_ITO)],
            lw=1.2,
        )
    ax.set_xlabel("landing error (rad)")
    ax.set_ylabel("fraction of pixels")
    ax.set_title(title, fontsize=8)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return save(fig, out_dir, "fig4_cdf")


FULL_HD = 1920 * 1080  # the budget's frame


def frame_ms_1080p(timing) -> tuple:
    """(ms per 1920x1080 frame, scaled): a point's measured frame time, scaled by pixel count
    when it was measured at another size (scaled = True, drawn hollow). Pixel-count scaling
    is what a per-pixel method costs once its fixed costs are small; it is marked, never
    hidden."""
    w, h = timing.get("size") or (1920, 1080)
    scaled = w * h != FULL_HD
    return timing["frame_ms"] * FULL_HD / (w * h), scaled


def pareto_figure(out_dir, doc, budget_ms):
    """Fig. 5: error (p99, max) against the time per 1920x1080 frame, every sweep point (hollow
    where scaled from a smaller measurement), the fronts and the budget."""
    pts = doc["points"]
    fams = sorted({p["family"] for p in pts})
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.0), sharey=False)
    for ax, stat in zip(axes, ("p99", "max"), strict=True):
        for k, fam in enumerate(fams):
            sel = [
                p
                for p in pts
                if p["family"] == fam and p["summary"]["error_rad"]["all"][stat] is not None
            ]
            for scaled in (False, True):
                sub = [p for p in sel if frame_ms_1080p(p["timing"])[1] == scaled]
                if not sub:
                    continue
                ax.loglog(
                    [frame_ms_1080p(p["timing"])[0] for p in sub],
                    [max(p["summary"]["error_rad"]["all"][stat], 1e-17) for p in sub],
                    "o",
                    ms=4,
                    color=OKABE_ITO[k % len(OKABE_ITO)],
                    mfc="none" if scaled else OKABE_ITO[k % len(OKABE_ITO)],
                    label=fam + (" (scaled)" if scaled else ""),
                )
        front = sorted(
            (frame_ms_1080p(p["timing"])[0], p["summary"]["error_rad"]["all"][stat])
            for p in pts
            if p[f"pareto_{stat}"]
        )
        if front:
            ax.loglog(*zip(*front, strict=True), "-", color="0.3", lw=1, label="Pareto front")
        ax.axvline(budget_ms, color=OKABE_ITO[3], ls="--", lw=1, label=f"{budget_ms:g} ms budget")
        ax.set_ylabel(f"{stat} landing error (rad)")
        ax.grid(alpha=0.3, which="both")
    fig.supxlabel(
        "time per 1920x1080 frame (ms; median of warm runs; hollow: measured smaller and "
        "scaled by pixel count)",
        fontsize=8,
    )
    axes[0].legend(fontsize=6)
    fig.suptitle(f"work-precision sweep on {doc['scene']}", fontsize=9)
    fig.tight_layout()
    return save(fig, out_dir, "fig5_pareto")


def horizon_figure(out_dir, doc):
    """Fig. 6: error and misclassification against |r/R - 1| on both sides, canonic and rain
    observers; the shadow radius along the fall and its difference to the reference."""
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    cfgs = sorted({p["config_name"] for p in doc["points"]})
    k = 0
    for obs in ("canonic", "rain"):
        for cfg in cfgs:
            for side, ls in ((1, "-"), (-1, "--")):
                sel = sorted(
                    (abs(p["r_over_R_minus_1"]), p)
                    for p in doc["points"]
                    if p["observer"] == obs
                    and p["config_name"] == cfg
                    and np.sign(p["r_over_R_minus_1"]) == side
                    and p["summary"]
                )
                if not sel:
                    continue
                x = [s[0] for s in sel]
                med = [
                    max(s[1]["summary"]["error_rad"]["all"]["median"] or 1e-17, 1e-17) for s in sel
                ]
                mis = [s[1]["summary"]["misclassified"] / s[1]["summary"]["pixels"] for s in sel]
                lab = f"{obs} {cfg} {'outside' if side > 0 else 'inside'}"
                c = OKABE_ITO[k % len(OKABE_ITO)]
                axes[0].loglog(x, med, ls, marker="o", ms=3, color=c, label=lab)
                axes[1].semilogx(x, mis, ls, marker="o", ms=3, color=c, label=lab)
            k += 1
    axes[0].set_xlabel("|r/R - 1|")
    axes[0].set_ylabel("median landing error (rad)")
    axes[1].set_xlabel("|r/R - 1|")
    axes[1].set_ylabel("misclassified fraction")
    axes[0].legend(fontsize=6)
    for ax in axes[:2]:
        ax.invert_xaxis()
        ax.grid(alpha=0.3, which="both")
    tr = doc["shadow_trajectory"]
    r = [f["r"] for f in tr["frames"]]
    ref = np.array([f["shadow_radius_px_reference"] for f in tr["frames"]])
    for j, cfg in enumerate(tr["jitter"]):
        v = np.array([f[f"shadow_radius_px_{cfg}"] for f in tr["frames"]])
        jit = tr["jitter"][cfg]
        axes[2].plot(
            r,
            v - ref,
            "o-",
            ms=3,
            color=OKABE_ITO[j],
            label=f"{cfg}: rms {jit['diff_rms_px']:.2f} px, roughness "
            f"{jit.get('roughness_fast_px', 0):.2f} vs "
            f"{jit.get('roughness_reference_px', 0):.2f} px",
        )
    axes[2].set_xlabel("observer r (R), free fall from rest at 6 R")
    axes[2].set_ylabel("shadow radius - reference (px)")
    axes[2].set_title(
        f"shadow size along the fall ({tr['width']}x{tr['height']}, fov {tr['fov_deg']:g} deg)",
        fontsize=8,
    )
    axes[2].invert_xaxis()
    axes[2].legend(fontsize=6)
    axes[2].grid(alpha=0.3)
    return save(fig, out_dir, "fig6_horizon")


def precision_figure(out_dir, images, maps, frame, families, results, pixel_rad):
    """Fig. 7: float16 / float32 / float64 error maps (thesis §7.3)."""
    ref_st = channel(render_file(images, "reference", frame, "status.exr"), "status")
    fig, axes = plt.subplots(len(families), 3, figsize=(11, 2.2 * len(families)), squeeze=False)
    for i, fam in enumerate(families):
        for j, cfg in enumerate(fam):
            fst = channel(render_file(images, cfg, frame, "status.exr"), "status")
            a = results[cfg]["summary"]["error_rad"]["all"]
            _error_panel(
                fig,
                axes[i, j],
                channel(os.path.join(maps, cfg, f"{frame}.exr"), "error_rad"),
                (ref_st == 0) & (fst == 0),
                pixel_rad,
                f"{cfg}: p99 {a['p99']:.1e} rad, {results[cfg]['summary']['misclassified']} miscl.",
                vmin=1e-13,
            )
    return save(fig, out_dir, "fig7_precision")


def fall_strip(out_dir, images, frames, rows, values, stem="fig8_fall"):
    """Fig. 8 (and Fig. 18, the fall looking at the disk): the fall through the horizon as a
    strip (rows: reference and fast paths), and a GIF of the reference beside the first fast
    path where Pillow can write one; stem names both."""
    fig, axes = plt.subplots(
        len(rows), len(frames), figsize=(1.6 * len(frames), 1.1 * len(rows) + 0.5), squeeze=False
    )
    for i, cfg in enumerate(rows):
        for j, fr in enumerate(frames):
            ax = axes[i, j]
            p = render_file(images, cfg, fr)
            if os.path.isfile(p):
                ax.imshow(srgb(read_exr(p)[0]), interpolation="nearest")
            else:
                ax.text(0.5, 0.5, "refused", ha="center", va="center", fontsize=7)
            ax.set_xticks([])
            ax.set_yticks([])
            if i == 0:
                ax.set_title(f"r = {values[j]:g} R", fontsize=7)
            if j == 0:
                ax.set_ylabel(cfg, fontsize=7)
    paths = save(fig, out_dir, stem)
    try:
        from matplotlib.animation import FuncAnimation, PillowWriter
    except ImportError:  # pragma: no cover - Pillow ships with matplotlib
        return paths
    fig, axes = plt.subplots(1, 2, figsize=(6, 2.0))
    ims = []
    for ax, cfg in zip(axes, rows[:2], strict=False):
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(cfg, fontsize=8)
        ims.append(ax.imshow(srgb(read_exr(render_file(images, cfg, frames[0]))[0])))

    def update(j):
        for im, cfg in zip(ims, rows[:2], strict=False):
            p = render_file(images, cfg, frames[j])
            im.set_data(
                srgb(read_exr(p)[0]) if os.path.isfile(p) else np.zeros_like(im.get_array())
            )
        fig.suptitle(f"r = {values[j]:g} R", fontsize=8)
        return ims

    anim = FuncAnimation(fig, update, frames=len(frames))
    gif = os.path.join(out_dir, f"{stem}.gif")
    anim.save(gif + ".tmp.gif", writer=PillowWriter(fps=2))
    os.replace(gif + ".tmp.gif", gif)
    plt.close(fig)
    return [*paths, gif]
