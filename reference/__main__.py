"""`python -m reference render [scene.toml] --out DIR`: reference render of a scene (the
embedded default when no file is given), written as the files of every render
(`diskio.write_render`): image.exr (linear), image.png (sRGB), status.png (colour-coded
fates), status.exr (the Status codes as floats) and render.json (status counts, timing,
provenance). `python -m reference bands --out DIR`: GHW 2019's bands of a face-on far
observer (`reference.ghw_bands`) as bands.json, bands.csv, bands.tex (a table a paper can
cite) and the figure bands.pdf / bands.png (n(b) = phi_total/2 pi with the edges; needs
matplotlib, the [report] extra). `python -m reference luminet --out DIR`: Luminet 1979's
isoradials (r = 6, 10, 20, 30 M at 80 deg, direct and secondary images) by the reference
beside Luminet's own closed form (`reference._luminet`), as luminet.json, luminet.csv and
the figure luminet.pdf / luminet.png. Every file is written atomically."""

import argparse
import dataclasses
import sys
import time

import jax

jax.config.update("jax_enable_x64", True)  # program entry: before any array exists

import diskio
import reference
import scene as sc


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m reference",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("render", help="render a scene with the reference")
    r.add_argument("scene", nargs="?", help="TOML scene file (default: the embedded scene)")
    r.add_argument("--out", default="reports/out/demo", help="output folder")
    r.add_argument(
        "--formulation", default="elliptic", choices=("elliptic", "kerr_schild", "binet")
    )
    r.add_argument("--rtol", type=float, default=1e-12, help="ODE formulations only")
    r.add_argument("--width", type=int, help="override camera.width")
    r.add_argument("--height", type=int, help="override camera.height")
    r.add_argument("--no-progress", action="store_true")
    bd = sub.add_parser("bands", help="GHW 2019's bands in b: table and figure")
    bd.add_argument("--out", default="reports/out/bands", help="output folder")
    bd.add_argument("--points", type=int, default=2000, help="samples of n(b) in the figure")
    lu = sub.add_parser("luminet", help="Luminet 1979's isoradials beside the reference's")
    lu.add_argument("--out", default="reports/out/luminet", help="output folder")
    lu.add_argument("--angles", type=int, default=181, help="image angles per curve")
    lu.add_argument("--inclination", type=float, default=80.0, help="deg from the disk's axis")
    args = ap.parse_args(argv)
    if args.cmd == "bands":
        return _bands(args)
    if args.cmd == "luminet":
        return _luminet(args)

    try:
        reference.initialize_from_env()  # jax.distributed when BH_COORDINATOR etc. are set
        s = sc.load(args.scene) if args.scene else sc.default()
        if args.width is not None or args.height is not None:
            # `is None`, not `or`: --width 0 must reach the camera's own check, not mean "keep".
            cam = dataclasses.replace(
                s.camera,
                width=s.camera.width if args.width is None else args.width,
                height=s.camera.height if args.height is None else args.height,
            )
            s = dataclasses.replace(s, camera=cam)
        cfg = reference.ReferenceConfig(
            formulation=args.formulation, rtol=args.rtol, atol=args.rtol
        )
        diskio.check_out_dir(args.out)  # before the render: a bad folder fails at once
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    res = reference.render(s, cfg, progress=not args.no_progress)
    dt = time.perf_counter() - t0
    if jax.process_index() != 0:  # every process holds the whole frame; one writes it
        return 0
    info = {
        "scene": s.name,
        "renderer": "reference",
        "config": dataclasses.asdict(cfg),
        "seconds_including_compile": dt,
        "provenance": diskio.provenance(),
    }
    diskio.write_render(args.out, res, info)
    print(
        f"{s.name}: {s.camera.width}x{s.camera.height} in {dt:.1f} s "
        f"({args.formulation}); {res.counts()}; wrote {args.out}/"
        + ", ".join(diskio.IMAGE_FILES + ("render.json",))
    )
    return 0


_BAND_ROWS = (  # (key of ghw_bands, what the edge is, GHW 2019's value in M)
    ("n=1/4", "lensed horizon's edge, n = 1/4", 2.85),
    ("n=3/4 below b_c", "direct image / lensing ring, n = 3/4", 5.02),
    ("n=5/4 below b_c", "lensing ring / photon ring, n = 5/4", 5.19),
    ("b_c", "critical impact parameter 3 sqrt 3 M", 5.196),
    ("n=5/4 above b_c", "photon ring / lensing ring, n = 5/4", 5.23),
    ("n=3/4 above b_c", "lensing ring / direct image, n = 3/4", 6.17),
)


def _bands(args) -> int:
    """The `bands` command: the edges to float64's resolution, the table, the figure."""
    import os

    import numpy as np

    if args.points < 10:
        print(f"error: --points must be >= 10, got {args.points}.", file=sys.stderr)
        return 2
    try:
        diskio.check_out_dir(args.out)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    edges = reference.ghw_bands(R=2.0)  # R = 2M: b in units of M
    rows = [{"edge": key, "meaning": what, "b_over_M": edges[key], "ghw2019_b_over_M": ghw}
            for key, what, ghw in _BAND_ROWS]  # fmt: skip
    diskio.write_json(os.path.join(args.out, "bands.json"),
                      {"edges_b_over_M": {r["edge"]: r["b_over_M"] for r in rows},
                       "rows": rows, "provenance": diskio.provenance()})  # fmt: skip
    diskio.write_csv(os.path.join(args.out, "bands.csv"), rows)
    tex = ["\\begin{tabular}{lrr}", "edge & $b/M$ & GHW 2019 \\\\", "\\hline"]
    tex += [f"{r['meaning']} & {r['b_over_M']:.12f} & {r['ghw2019_b_over_M']} \\\\" for r in rows]
    tex += ["\\end{tabular}", ""]
    diskio.write_text(os.path.join(args.out, "bands.tex"), "\n".join(tex))
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("bands: the table is written; the figure needs matplotlib (pip install "
              "'bh-validation-suite[report]')", file=sys.stderr)  # fmt: skip
        return 0
    b = np.linspace(0.5, 9.0, args.points)
    n = reference.total_swept(b, R=2.0) / (2 * np.pi)
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    bc = edges["b_c"]
    ax.plot(b[b < bc], n[b < bc], color="k", lw=1.2)
    ax.plot(b[b > bc], n[b > bc], color="k", lw=1.2)
    for level in (0.25, 0.75, 1.25):
        ax.axhline(level, color="0.6", lw=0.6, ls=":")
    spans = [(edges["n=3/4 below b_c"], edges["n=5/4 below b_c"], "C0", "lensing ring"),
             (edges["n=5/4 below b_c"], edges["n=5/4 above b_c"], "C3", "photon ring"),
             (edges["n=5/4 above b_c"], edges["n=3/4 above b_c"], "C0", None)]  # fmt: skip
    for lo, hi, c, label in spans:
        ax.axvspan(lo, hi, color=c, alpha=0.18, lw=0, label=label)
    ax.axvline(edges["n=1/4"], color="0.3", lw=0.8, ls="--", label="lensed horizon")
    ax.set(xlabel="impact parameter b / M", ylabel="n = phi_total / 2 pi", ylim=(0, 2.0),
           title="Face-on far observer, disk to the horizon (GHW 2019)")  # fmt: skip
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    _figure_files(fig, args.out, "bands")
    plt.close(fig)
    print(f"bands: wrote {args.out}/bands.json, bands.csv, bands.tex, bands.pdf, bands.png")
    return 0


def _figure_files(fig, out, stem):
    import io
    import os

    for ext in ("pdf", "png"):
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, dpi=150, metadata={"CreationDate": None} if ext == "pdf"
                    else None)  # fmt: skip
        diskio.write_bytes(os.path.join(out, f"{stem}.{ext}"), buf.getvalue())


def _luminet(args) -> int:
    """The `luminet` command: the isoradials by both, their differences, the figure."""
    import math
    import os

    import numpy as np

    from ._luminet import B_C, isoradials

    if args.angles < 8:
        print(f"error: --angles must be >= 8, got {args.angles}.", file=sys.stderr)
        return 2
    if not 0.0 < args.inclination < 90.0:
        print(f"error: --inclination must be in (0, 90) deg, got {args.inclination}.",
              file=sys.stderr)  # fmt: skip
        return 2
    try:
        diskio.check_out_dir(args.out)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    d = isoradials(inclination_deg=args.inclination, n_alpha=args.angles)
    alpha = d["alpha"]
    rows = []
    for c in d["curves"]:
        both = np.isfinite(c["b_ours"]) & np.isfinite(c["b_luminet"])
        db = np.abs(c["b_ours"] - c["b_luminet"])[both]
        rows.append({"image": "direct" if c["n"] == 0 else "secondary", "n": c["n"],
                     "r_over_M": c["r"], "angles": int(np.isfinite(c["b_ours"]).sum()),
                     "compared": int(both.sum()),
                     "max_abs_db_over_M": float(db.max()) if db.size else None})  # fmt: skip

    def clean(v):
        return [None if not np.isfinite(x) else float(x) for x in v]

    doc = {"inclination_deg": d["inclination_deg"], "alpha_rad": clean(alpha),
           "curves": [{"n": c["n"], "r_over_M": c["r"], "b_ours_over_M": clean(c["b_ours"]),
                       "b_luminet_over_M": clean(c["b_luminet"])} for c in d["curves"]],
           "rows": rows, "max_abs_db_over_M": d["max_abs_db"],
           "provenance": diskio.provenance()}  # fmt: skip
    diskio.write_json(os.path.join(args.out, "luminet.json"), doc)
    diskio.write_csv(os.path.join(args.out, "luminet.csv"), rows)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("luminet: the data are written; the figure needs matplotlib (pip install "
              "'bh-validation-suite[report]')", file=sys.stderr)  # fmt: skip
        return 0
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    t = np.linspace(0, 2 * math.pi, 400)
    ax.plot(B_C * np.sin(t), B_C * np.cos(t), color="0.7", lw=0.6, ls=":", label="b = b_c")
    colours = {6.0: "C3", 10.0: "C1", 20.0: "C2", 30.0: "C0"}
    for c in d["curves"]:
        x, y = c["b_ours"] * np.sin(alpha), -c["b_ours"] * np.cos(alpha)  # alpha from below
        col = colours.get(c["r"], "k")
        lab = f"r = {c['r']:g} M" if c["n"] == 0 else None
        ax.plot(x, y, color=col, lw=1.0, ls="-" if c["n"] == 0 else "--", label=lab)
        bl = c["b_luminet"]
        step = max(1, len(alpha) // 36)
        ax.plot((bl * np.sin(alpha))[::step], (-bl * np.cos(alpha))[::step], "o", ms=2.2,
                mfc="none", color=col)  # fmt: skip
    ax.plot([], [], "o", ms=3, mfc="none", color="k", label="Luminet 1979, eq. 13")
    ax.plot([], [], "--", color="k", lw=1.0, label="secondary images")
    ax.set_aspect("equal")
    ax.set(xlabel="x / M", ylabel="y / M",
           title=f"Isoradials at {d['inclination_deg']:g} deg: reference (lines), Luminet "
                 f"(circles); max |db| = {d['max_abs_db']:.1e} M")  # fmt: skip
    ax.title.set_fontsize(8)
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    _figure_files(fig, args.out, "luminet")
    plt.close(fig)
    print(
        f"luminet: max |b_ours - b_luminet| = {d['max_abs_db']:.2e} M over "
        f"{sum(r['compared'] for r in rows)} points; wrote {args.out}/luminet.json, "
        "luminet.csv, luminet.pdf, luminet.png"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
