"""The report's disk sections (issue 34, part 5): Figs. 14-18 and their tables, from the
harness's disk results under the report's data folder (`make report` writes them all):

- compare-disk/    `compare` on the disk catalogue with --images (the sigma family, exact);
- compare-disk-k1/ the same with --scene-set disk.max_order=1 (Bruneton 2020's method finds
                   one crossing each side of the apsis; sigma beside it on the same frames);
- disk-fall/       `compare --images` on reports/scenes/disk-fall.toml (the fall looking at the
                   disk);
- ring/            the `ring` command (GHW's widths by order, the Lyapunov limit).

Plotting and tabulating only: every number comes from a harness JSON or EXR (each order's
image apart is the harness's orders.exr, `benchmarks.harness._disk_metrics.order_images`)."""

import os

import numpy as np

from ._tables import _data, maybe_result, table

DISK_DATA = ("compare-disk", "compare-disk-k1", "disk-fall", "ring")
SUBIMAGE_VIEWS = ("disk/face-on", "disk/m87")  # Fig. 15's rows
ORDERS = 3  # k = 0, 1, 2: the catalogue's max_order


def load_disk_result(data, name):
    """One disk result (`DISK_DATA`) under the data folder, or None where it has not run."""
    file = "ring.json" if name == "ring" else "compare.json"
    return maybe_result(os.path.join(data, name, file))


def _by_frame(doc):
    res = {}
    for r in (doc or {}).get("results", []):
        res.setdefault(r["frame"], {})[r["config_name"]] = r
    return res


def _orders(r):
    d = ((r or {}).get("summary") or {}).get("disk") or {}
    return d.get("orders")


def _error_grid(F, figs_dir, folder, res, renderer, stem):
    """Fig. 14: rows the disk scenes, columns the reference's image, the renderer's and its
    |dr|/r per order k (log10, where both renders cross the disk at k)."""
    plt = F.plt
    frames = [f for f, by in res.items() if renderer in by and _orders(by[renderer])]
    if not frames:
        return []
    images, maps = os.path.join(folder, "images"), os.path.join(folder, "maps")
    K = max(len(_orders(res[f][renderer])) for f in frames)  # max_order + 1 of the run
    fig, axes = plt.subplots(len(frames), 2 + K, squeeze=False,
                             figsize=(1.9 * (2 + K), 1.25 * len(frames) + 0.6))  # fmt: skip
    im = None
    for i, frame in enumerate(frames):
        fs = res[frame][renderer]["file_stem"]
        for j, who in enumerate(("reference", renderer)):
            p = F.render_file(images, who, fs)
            ax = axes[i, j]
            if os.path.isfile(p):
                ax.imshow(F.srgb(F.read_exr(p)[0]), interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            if i == 0:
                ax.set_title(who, fontsize=8)
            if j == 0:
                ax.set_ylabel(frame.removeprefix("disk/"), fontsize=7)
        px, names = F.read_exr(os.path.join(maps, renderer, f"{fs}.exr"))
        for k in range(K):
            ax = axes[i, 2 + k]
            ax.set_xticks([])
            ax.set_yticks([])
            if i == 0:
                ax.set_title(f"|dr|/r, k = {k}", fontsize=8)
            name = f"disk_radius_rel_k{k}"
            if name not in names:
                continue
            e = px[..., names.index(name)].astype(np.float64)
            shown = np.where(e > 0, np.log10(np.maximum(e, 1e-12)), np.nan)
            ax.set_facecolor("0.85")
            im = ax.imshow(shown, vmin=-12, vmax=-1, cmap="viridis", interpolation="nearest")
    if im is not None:
        cb = fig.colorbar(im, ax=axes[:, 2:].ravel().tolist(), shrink=0.6)
        cb.set_label("log10 |dr| / r (grey: no crossing on the disk in both)", fontsize=7)
    return F.save(fig, figs_dir, stem)


def _order_rows(res, renderers):
    rows = []
    for frame, by in res.items():
        for cfg in renderers:
            r = by.get(cfg)
            if r is None:
                continue
            if r.get("refused") or r.get("error"):
                why = (r.get("refused") or r.get("error"))[:60]
                rows.append([frame, cfg, *([None] * 9), f"not supported: {why}"])
                continue
            for k, o in sorted((_orders(r) or {}).items(), key=lambda kv: int(kv[0])):
                ra, az = o["radius_rel"]["all"], o["azimuth_rad"]["all"]
                g = (o.get("g_rel") or {}).get("all") or {}
                rows.append([frame, cfg, int(k), o["hits_reference"], o["hit_mismatch"],
                             ra["median"], ra["p99"], ra["max"], az["p99"], g.get("p99"),
                             o["flux_rel"]])  # fmt: skip
    return rows


def _subimages(F, figs_dir, folder, res):
    """Fig. 15: the reference's image and its orders k = 0, 1, 2 apart (each panel scaled to
    its own 99.9th percentile, since order k + 1 is ~e^-pi as bright)."""
    plt = F.plt
    views = [v for v in SUBIMAGE_VIEWS if v in res]
    if not views:
        return []
    fs = {v: next(iter(res[v].values()))["file_stem"] for v in views}
    images = os.path.join(folder, "images")
    fig, axes = plt.subplots(len(views), 1 + ORDERS, squeeze=False,
                             figsize=(2.2 * (1 + ORDERS), 1.45 * len(views) + 0.4))  # fmt: skip
    for i, v in enumerate(views):
        p = F.render_file(images, "reference", fs[v])
        axes[i, 0].imshow(F.srgb(F.read_exr(p)[0]), interpolation="nearest")
        axes[i, 0].set_ylabel(v.removeprefix("disk/"), fontsize=7)
        px, names = F.read_exr(F.render_file(images, "reference", fs[v], "orders.exr"))
        for k in range(ORDERS):
            rgb = np.stack([px[..., names.index(f"{c}.k{k}")] for c in "RGB"], axis=-1)
            top = np.percentile(rgb.max(axis=-1), 99.9)
            axes[i, 1 + k].imshow(F.srgb(rgb / top if top > 0 else rgb), interpolation="nearest")
            if i == 0:
                axes[i, 1 + k].set_title(f"n = {k} (scaled to its own p99.9)", fontsize=7)
        if i == 0:
            axes[i, 0].set_title("reference", fontsize=8)
    for ax in axes.ravel():
        ax.set_xticks([])
        ax.set_yticks([])
    return F.save(fig, figs_dir, "fig15_subimages")


def _ring(F, figs_dir, tab_dir, dat_dir, ring, sections):
    """Fig. 16 and its table: the widths in b of each order's band per view and cut, their
    ratios and the flux ratios, against the Lyapunov limit e^-gamma and GHW 2019's values."""
    plt = F.plt
    lyap = ring["lyapunov_limit"]
    rows = []
    fig, ax = plt.subplots(figsize=(4.6, 3.0))
    for view, by in ring["views"].items():
        for who, v in by.items():
            if not isinstance(v, dict):
                rows.append([view, who, *([None] * 6), f"not supported: {v[:60]}"])
                continue
            for cut, w in v["width_b_R"].items():
                ratio = v["width_ratio"][cut]
                rows.append([view, who, cut, *w, ratio[-1], v["flux_ratio"][-1], ""])
                if who in ("reference", "sigma"):
                    ax.semilogy(range(len(w)), w, "o-" if who == "reference" else "x--",
                                label=f"{view}, {cut}: {who}")  # fmt: skip
    k = np.arange(ORDERS)
    ref = next((r for r in rows if r[1] == "reference" and r[4] is not None), None)
    if ref is not None:  # the limit's slope through the reference's first k = 1 width
        ax.semilogy(k, ref[4] * lyap ** (k - 1.0), ":", color="0.4",
                    label=f"x {lyap:.4f} per order (Lyapunov e^-gamma, from k = 1)")  # fmt: skip
    ax.set_xlabel("crossing order k")
    ax.set_ylabel("width of the order's band in b (R)")
    ax.set_xticks(list(k))
    ax.legend(fontsize=5)
    figures = F.save(fig, figs_dir, "fig16_ring")
    ghw = ring["ghw"]
    pub = ghw["published"]
    md = table(tab_dir, "ring",
               ["view", "renderer", "cut", "k=0 width (R)", "k=1 width (R)", "k=2 width (R)",
                "w2/w1", "flux k2/k1", "note"], rows,
               f"The rings by order (the `ring` command): Lyapunov limit e^-gamma = {lyap:.4f}; "
               f"GHW 2019 far face-on: lensing ring {ghw['lensing_ring_width_M']:.4f} M "
               f"(published {pub['lensing_ring_width_M']:.3f}), photon ring "
               f"{ghw['photon_ring_width_M']:.4f} M ({pub['photon_ring_width_M']:.3f}), ratio "
               f"{ghw['photon_over_lensing']:.4f} ({pub['photon_over_lensing']:.4f})")  # fmt: skip
    _data(dat_dir, "fig16_ring", {"rows": rows, "ghw": ghw, "lyapunov_limit": lyap})
    sections.append(("Fig. 16: the lensing and photon rings by order, against GHW 2019 and the "
                     "Lyapunov limit", "fig16_ring", md))  # fmt: skip
    return figures


def _pareto(F, figs_dir, dat_dir, docs):
    """Fig. 17: each renderer's warm frame time against its |dr|/r p99 at k = 0 (medians over
    the disk scenes it renders), the front drawn through the points no other beats in both."""
    plt = F.plt
    pts = {}
    for label, res in docs:
        for by in res.values():
            for cfg, r in by.items():
                o = _orders(r)
                p99 = o["0"]["radius_rel"]["all"]["p99"] if o else None
                if p99 is None or r.get("render_warm_s") is None:
                    continue
                key = f"{cfg}{label}"
                pts.setdefault(key, ([], []))
                pts[key][0].append(1e3 * r["render_warm_s"])
                pts[key][1].append(p99)
    if not pts:
        return []
    med = {k: (float(np.median(t)), float(np.median(e))) for k, (t, e) in pts.items()}

    def beaten(t, e):
        return any(t2 <= t and e2 <= e and (t2, e2) != (t, e) for t2, e2 in med.values())

    front = sorted(k for k, (t, e) in med.items() if not beaten(t, e))
    fig, ax = plt.subplots(figsize=(4.6, 3.0))
    for k, (t, e) in med.items():
        ax.loglog([t], [max(e, 1e-16)], "o" if k in front else "x", label=k)
    f = sorted(med[k] for k in front)
    ax.loglog([p[0] for p in f], [max(p[1], 1e-16) for p in f], "-", color="0.5", lw=0.8)
    ax.set_xlabel("frame time, warm (ms; CPU, the report's size)")
    ax.set_ylabel("|dr| / r at k = 0, p99 (median over scenes)")
    ax.legend(fontsize=6)
    _data(dat_dir, "fig17_disk_pareto", {"points": med, "front": front})
    return F.save(fig, figs_dir, "fig17_disk_pareto")


def disk_sections(F, figs_dir, tab_dir, dat_dir, data, sections) -> list:
    """Figs. 14-18 from the disk results present under data (module docstring); each
    section only where its results exist. Returns the figure files written."""
    docs = {n: load_disk_result(data, n) for n in DISK_DATA}
    figures = []
    cmp, k1 = _by_frame(docs["compare-disk"]), _by_frame(docs["compare-disk-k1"])
    runs = [(n, r) for n, r in (("compare-disk", cmp), ("compare-disk-k1", k1)) if r]
    for name, res in runs:
        folder = os.path.join(data, name)
        cfgs = sorted({c for by in res.values() for c in by})
        for cfg in cfgs:
            suffix = "_k1" if name.endswith("k1") else ""
            figures += _error_grid(F, figs_dir, folder, res, cfg, f"fig14_disk_{cfg}{suffix}")
    if runs:
        rows = []
        for name, res in runs:
            cfgs = sorted({c for by in res.values() for c in by})
            rows += [[name.replace("compare-disk", "max_order 2").replace("max_order 2-k1",
                      "max_order 1"), *r] for r in _order_rows(res, cfgs)]  # fmt: skip
        md = table(tab_dir, "disk_orders",
                   ["run", "frame", "renderer", "k", "hits (ref)", "hit mismatch",
                    "|dr|/r median", "|dr|/r p99", "|dr|/r max", "azimuth p99 (rad)",
                    "g_rel p99", "flux_rel"], rows,
                   "The disk catalogue by crossing order, each renderer against the reference "
                   "(compare disk/<name>; Bruneton 2020 at max_order 1, its method's two "
                   "crossings)")  # fmt: skip
        _data(dat_dir, "fig14_disk", {"rows": rows})
        sections.append(("Fig. 14: the disk catalogue, the reference beside each renderer, "
                         "|dr|/r per order", "fig14_disk_sigma", md))  # fmt: skip
    if cmp:
        figures += _subimages(F, figs_dir, os.path.join(data, "compare-disk"), cmp)
        if figures and figures[-1].endswith("fig15_subimages.png"):
            sections.append(("Fig. 15: the n = 0, 1, 2 images apart (the reference)",
                             "fig15_subimages", ""))  # fmt: skip
    if docs["ring"] is not None:
        figures += _ring(F, figs_dir, tab_dir, dat_dir, docs["ring"], sections)
    if runs:
        got = _pareto(F, figs_dir, dat_dir, [("", cmp), (" (max_order 1)", k1)])
        if got:
            figures += got
            sections.append(("Fig. 17: disk error against frame time (Pareto)",
                             "fig17_disk_pareto", ""))  # fmt: skip
    fall = _by_frame(docs["disk-fall"])
    frames = sorted((int(f.split("[")[1].rstrip("]")), by) for f, by in fall.items() if "[" in f)
    if frames and all("sigma" in by for _, by in frames):
        import benchmarks

        stems = [by["sigma"]["file_stem"] for _, by in frames]
        scene = os.path.join(os.path.dirname(__file__), "scenes", "disk-fall.toml")
        values = list(benchmarks.catalogue(scene).values)
        figures += F.fall_strip(figs_dir, os.path.join(data, "disk-fall", "images"), stems,
                                ["reference", "sigma"], values, stem="fig18_disk_fall")  # fmt: skip
        _data(dat_dir, "fig18_disk_fall", {"frames": stems, "r": values})
        sections.append(("Fig. 18: the fall through the horizon looking at the disk (GIF beside "
                         "it)", "fig18_disk_fall", ""))  # fmt: skip
    return figures
