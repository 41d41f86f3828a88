"""`python -m reports [--data DIR] [--run NAME]`: the harness's results under DIR (the
folders compare/, sweep/, horizon/, geodesics/, timing/ that `make report` fills) become
reports/out/<run>/: index.md and index.html, figures/ (PDF and PNG, each with its data in
data/), tables/ (CSV and LaTeX). Plots and tabulates only."""

import argparse
import os
import shutil
import sys

import numpy as np

import benchmarks

from ._disk import DISK_DATA
from ._disk import disk_sections as _disk_sections
from ._disk import load_disk_result as _disk_load
from ._index import write_index as _index
from ._sections import fig7_cone as _fig7_cone
from ._sections import fig9_drift as _fig9_drift
from ._sections import fig10_shift as _fig10_shift
from ._sections import fig11_antialias as _fig11_antialias
from ._sections import fig12_bands as _fig12_bands
from ._sections import fig13_luminet as _fig13_luminet
from ._tables import _data, table
from ._tables import maybe_result as _maybe

PRECISION_FAMILIES = (("thesis-f16", "thesis", "thesis-f64"), ("sigma-f16", "sigma", "sigma-f64"))
SCENE_ROWS = ("thesis", "sigma", "bruneton2020-sphere")  # renderers drawn per frame (Fig. 3)
# the configurations the report expects in compare/ (`make report` runs exactly these); the
# CDF figure draws all of them
REPORT_CONFIGS = (
    "thesis",
    "thesis-linear",
    "thesis-f16",
    "thesis-f64",
    "thesis-gpu",
    "thesis-gpu-f16",
    "sigma",
    "sigma-f16",
    "sigma-f64",
)


HARNESS = (
    "compare",
    "sweep",
    "horizon",
    "geodesics",
    "timing",
    "cone",
    "drift",
    "shift",
    "antialias",
    "bands",
    "luminet",
)


def build(data: str, out: str) -> dict:
    """Build the report from the harness results present in `data` (any of compare/, sweep/,
    horizon/, geodesics/, timing/; `make report` runs them all) into `out`: the sections
    whose results exist, every renderer of a run side by side. Returns a manifest
    {figures: [...], tables: [...], summary: str, sections: [...], missing: [...]}."""
    from . import _figures as F  # here: matplotlib is only needed to build

    docs = {n: _maybe(os.path.join(data, n, f"{n}.json")) for n in HARNESS}
    missing = [n for n, d in docs.items() if d is None]
    disk_present = [n for n in DISK_DATA if os.path.isdir(os.path.join(data, n))]
    missing += [n for n in DISK_DATA if n not in disk_present]
    if len(missing) == len(HARNESS) + len(DISK_DATA):
        raise ValueError(
            f"missing harness result: none of {', '.join(f'{n}/{n}.json' for n in HARNESS)} "
            f"under {data!r}: run `make report` (or a harness command, e.g. `python -m "
            f"benchmarks compare --images --out {data}/compare`) first."
        )
    cmp, sweep, hor, geo, timing, cone, drift, shift, aa, bands, lum = (docs[n] for n in HARNESS)
    figs_dir, tab_dir, dat_dir = (os.path.join(out, d) for d in ("figures", "tables", "data"))
    for d in (figs_dir, tab_dir, dat_dir):
        os.makedirs(d, exist_ok=True)
    for name in HARNESS:
        if docs[name] is not None:
            shutil.copyfile(
                os.path.join(data, name, f"{name}.json"), os.path.join(dat_dir, f"{name}.json")
            )
    images = os.path.join(data, "compare", "images")
    maps = os.path.join(data, "compare", "maps")
    has_images = os.path.isdir(os.path.join(images, "reference"))
    res = {}
    for r in (cmp or {}).get("results", []):
        res.setdefault(r["frame"], {})[r["config_name"]] = r
    typ = res.get("typical", {})
    figures, sections = [], []

    # Fig. 1
    if geo is not None:
        figures += _fig1(F, figs_dir, tab_dir, dat_dir, geo, sections)
    if cmp is not None:
        figures += _compare_sections(F, figs_dir, tab_dir, dat_dir, res, typ, images, maps,
                                     has_images, sections)  # fmt: skip
    if sweep is not None:
        budget = timing["budget_ms"] if timing else 16.0
        figures += _fig5(F, figs_dir, tab_dir, dat_dir, sweep, budget, sections)
    if hor is not None:
        figures += _fig6(F, figs_dir, tab_dir, dat_dir, hor, sections)
    if cone is not None:
        figures += _fig7_cone(F, figs_dir, tab_dir, dat_dir, cone, os.path.join(data, "cone"),
                              sections)  # fmt: skip
    if cmp is not None and has_images:
        figures += _fig78(F, figs_dir, dat_dir, res, typ, images, maps, sections)
    if drift is not None:
        figures += _fig9_drift(F, figs_dir, tab_dir, dat_dir, drift, sections)
    if shift is not None:
        figures += _fig10_shift(figs_dir, tab_dir, dat_dir, shift, os.path.join(data, "shift"),
                                sections)  # fmt: skip
    if aa is not None:
        figures += _fig11_antialias(figs_dir, tab_dir, dat_dir, aa, os.path.join(data, "antialias"),
                                    sections)  # fmt: skip
    if bands is not None:
        figures += _fig12_bands(figs_dir, tab_dir, dat_dir, bands, os.path.join(data, "bands"),
                                sections)  # fmt: skip
    if lum is not None:
        figures += _fig13_luminet(figs_dir, tab_dir, dat_dir, lum, os.path.join(data, "luminet"),
                                  sections)  # fmt: skip
    figures += _disk_sections(F, figs_dir, tab_dir, dat_dir, data, sections)  # Figs. 14-18
    t_md = _timing_table(tab_dir, timing) if timing is not None else ""
    summary = _summary(typ, hor, sweep, timing, geo, res)
    present = [d for d in docs.values() if d is not None]
    present += [d for d in (_disk_load(data, n) for n in disk_present) if d is not None]
    prov = present[0]["provenance"]
    _index(out, summary, sections, t_md, prov, missing)
    return {
        "figures": figures,
        "tables": sorted(os.listdir(tab_dir)),
        "summary": summary,
        "sections": [t for t, _, _ in sections],
        "missing": missing,
    }


def _fig1(F, figs_dir, tab_dir, dat_dir, geo, sections):
    figures = F.geodesics_figure(figs_dir, geo)
    _data(dat_dir, "fig1_geodesics", geo["rays"])
    geo_rows = [
        [ray["psi_deg"], ray["ends"], label, e["max"]]
        for ray in geo["rays"]
        for label, e in ray["error"].items()
    ]
    sections.append(
        (
            "Fig. 1: integration error along typical geodesics (thesis Fig. 4.2)",
            "fig1_geodesics",
            table(
                tab_dir,
                "geodesics",
                ["psi (deg)", "ends", "scheme", "max |du| (1/R)"],
                geo_rows,
                "Scheme error along geodesics",
            ),
        )
    )
    return figures


def _note(r):
    """A catalogue row's note: why a renderer has no statistics for the frame."""
    if r.get("error"):
        return f"error: {r['error'][:60]}"
    if r.get("refused"):
        return f"not supported: {r['refused'][:60]}"
    return ""


def _compare_sections(F, figs_dir, tab_dir, dat_dir, res, typ, images, maps, has_images,
                      sections):  # fmt: skip
    """Fig. 2 (when the thesis's two crossings ran), Fig. 3 (renders: with --images) and the
    catalogue table of every renderer of the run, Fig. 4 (CDFs of what ran on 'typical')."""
    figures = []
    if has_images and all(c in typ and typ[c]["summary"] for c in ("thesis-linear", "thesis")):
        pix = typ["thesis"]["pixel_rad"]
        figures += F.crossing_figure(figs_dir, images, maps, "typical", typ, pix)
        _data(dat_dir, "fig2_crossing", {c: typ[c]["summary"] for c in ("thesis-linear", "thesis")})
        sections.append(
            ("Fig. 2: linear against Newton crossing (thesis Fig. 4.3)", "fig2_crossing", "")
        )
    cat_rows = []
    for frame, by in res.items():
        drawn = [c for c in SCENE_ROWS if c in by] or sorted(by)[:3]
        stem = by[drawn[0]]["file_stem"]
        if has_images:
            rows = [(c, os.path.join(maps, c, f"{stem}.exr"), by[c]["summary"]) for c in drawn]
            figures += F.scene_figure(
                figs_dir, f"fig3_{stem}", stem, rows, images, by[drawn[0]]["pixel_rad"]
            )
            _data(dat_dir, f"fig3_{stem}", {c: by[c]["summary"] for c in drawn})
        for c in sorted(by):
            s = by[c]["summary"]
            if s is None:
                cat_rows.append([frame, c, None, None, None, None, None, _note(by[c])])
                continue
            a = s["error_rad"]["all"]
            de = (s.get("delta_e_2000") or {}).get("p99")
            cat_rows.append([frame, c, a["median"], a["p99"], a["max"], s["misclassified"], de, ""])
    cat_md = table(
        tab_dir,
        "catalogue",
        ["frame", "renderer", "median (rad)", "p99 (rad)", "max (rad)", "misclassified",
         "CIEDE2000 p99", "note"],
        cat_rows,
        "Landing error against the reference per catalogue frame",
    )  # fmt: skip
    title = "every catalogue scene, every renderer of the run"
    if has_images:
        sections.append((f"Fig. 3: {title} (reference, renderer, error, status)", "fig3_typical",
                         cat_md))  # fmt: skip
    else:
        sections.append((f"Table: {title}", None, cat_md))
    if has_images and "typical" in res:
        ref_st = F.channel(F.render_file(images, "reference", "typical", "status.exr"), "status")
        curves = {}
        for c in sorted(typ):
            fp = F.render_file(images, c, "typical", "status.exr")
            if typ[c]["summary"] is None or not os.path.isfile(fp):
                continue
            fst = F.channel(fp, "status")
            err = F.channel(os.path.join(maps, c, "typical.exr"), "error_rad")
            curves[c] = np.sort(err[(ref_st == 0) & (fst == 0)].astype(np.float64))
        if curves:
            figures += F.cdf_figure(figs_dir, curves, "per-pixel landing error, scene 'typical'")
            _data(dat_dir, "fig4_cdf", {c: np.percentile(v, [10, 50, 90, 99, 99.9, 100]).tolist()
                                        for c, v in curves.items()})  # fmt: skip
            sections.append(("Fig. 4: error distributions", "fig4_cdf", ""))
    return figures


def _fig5(F, figs_dir, tab_dir, dat_dir, sweep, budget_ms, sections):
    # a sweep of a disk scene records the points its renderers decline (no summary): off it
    sweep = dict(sweep, points=[p for p in sweep["points"] if p.get("summary") is not None])
    figures = F.pareto_figure(figs_dir, sweep, budget_ms)
    sw_rows = [
        [
            p["label"],
            p["timing"]["frame_ms"],
            F.frame_ms_1080p(p["timing"])[0],
            p["summary"]["error_rad"]["all"]["p99"],
            p["summary"]["error_rad"]["all"]["max"],
            p["summary"]["misclassified"],
            "yes" if p["pareto_p99"] else "",
        ]
        for p in sweep["points"]
    ]
    sw_md = table(
        tab_dir,
        "sweep",
        ["point", "frame ms (measured)", "ms per 1920x1080", "p99 (rad)", "max (rad)",
         "misclassified", "front (p99)"],
        sw_rows,
        f"Work-precision sweep, errors at {sweep['width']}x{sweep['height']}",
    )  # fmt: skip
    _data(dat_dir, "fig5_pareto", sw_rows)
    sections.append(("Fig. 5: error against time, the Pareto front", "fig5_pareto", sw_md))
    return figures


def _fig6(F, figs_dir, tab_dir, dat_dir, hor, sections):
    figures = F.horizon_figure(figs_dir, hor)
    hz_rows = [
        [
            p["observer"],
            p["r_over_R_minus_1"],
            p["config_name"],
            None if p["summary"] is None else p["summary"]["error_rad"]["all"]["median"],
            None if p["summary"] is None else p["summary"]["misclassified"],
            p["blockiness"].get("pixels_per_sample_p99"),
        ]
        for p in hor["points"]
    ]
    hz_md = table(
        tab_dir,
        "horizon",
        ["observer", "r/R - 1", "renderer", "median (rad)", "misclassified",
         "px per interval (p99)"],
        hz_rows,
        "Error and misclassification near the horizon",
    )  # fmt: skip
    _data(dat_dir, "fig6_horizon", {"points": hz_rows, "shadow": hor["shadow_trajectory"]})
    sections.append(("Fig. 6: the horizon sweep and the shadow's jitter", "fig6_horizon", hz_md))
    return figures


def _fig78(F, figs_dir, dat_dir, res, typ, images, maps, sections):
    figures = []
    fams = [f for f in PRECISION_FAMILIES if all(c in typ for c in f)]
    if fams:
        pix = typ[fams[0][1]]["pixel_rad"]
        figures += F.precision_figure(figs_dir, images, maps, "typical", fams, typ, pix)
        _data(dat_dir, "fig7_precision", {c: typ[c]["summary"] for f in fams for c in f})
        sections.append((
            "Fig. 7b: float16 / float32 / float64 on the static typical scene (no motion, so "
            "not §7.3's artifact: that is Fig. 7)", "fig7_precision", ""))  # fmt: skip
    fall = sorted(
        (int(f.split("[")[1].rstrip("]")), by)
        for f, by in res.items()
        if f.startswith("fall-crossing[")
    )
    if fall and all("sigma" in by and "thesis" in by for _, by in fall):
        stems = [by["sigma"]["file_stem"] for _, by in fall]
        values = list(benchmarks.catalogue("fall-crossing").values)
        figures += F.fall_strip(figs_dir, images, stems, ["reference", "sigma", "thesis"], values)
        _data(dat_dir, "fig8_fall", {"frames": stems, "r": values})
        sections.append(("Fig. 8: a fall through the horizon", "fig8_fall", ""))
    return figures


def _timing_table(tab_dir, timing):
    t_rows = [
        [c, t["table_build_ms"], t["shade_ms"], t["frame_ms"], t["fps"],
         "yes" if t["within_budget"] else "no"]
        for c, t in timing["configs"].items()
    ]  # fmt: skip
    t_rows += [[c, None, None, None, None, f"not supported: {why}"]
               for c, why in timing.get("refused", {}).items()]  # fmt: skip
    return table(
        tab_dir,
        "timing",
        ["renderer", "table ms", "per-pixel ms", "frame ms", "fps",
         f"within {timing['budget_ms']:g} ms"],
        t_rows,
        f"Frame time at {timing['width']}x{timing['height']} on {timing['provenance']['device']}",
    )  # fmt: skip


def _summary(typ, hor, sweep, timing, geo, res):
    """The report's opening paragraph, from the results present."""
    parts = []
    th = (typ.get("thesis") or {}).get("summary")
    sg = (typ.get("sigma") or {}).get("summary")
    if th:
        parts.append(
            f"On the thesis's typical scene ({th['width']}x{th['height']}), the faithful port "
            f'"thesis" lands within a median [{th["error_rad"]["all"]["median"]:.1e} rad]'
            f"(data/compare.json) of the reference with p99 {th['error_rad']['all']['p99']:.1e} "
            f"rad and {th['misclassified']} misclassified pixels."
        )
    if sg:
        parts.append(
            f'The observer-frame table "sigma" reaches p99 [{sg["error_rad"]["all"]["p99"]:.1e} '
            f"rad](data/compare.json) with {sg['misclassified']} misclassified."
        )
    others = sorted({c for by in res.values() for c in by} - {"thesis", "sigma"})
    if others:
        parts.append(f"Also compared on the catalogue: {', '.join(others)} (table below).")
    if hor is not None:
        hp = {(p["observer"], p["r_over_R_minus_1"], p["config_name"]): p for p in hor["points"]}
        eps = min(abs(p["r_over_R_minus_1"]) for p in hor["points"] if p["r_over_R_minus_1"])
        ht, hs = hp.get(("rain", eps, "thesis")), hp.get(("rain", eps, "sigma"))
        if ht and hs and ht["summary"] and hs["summary"]:
            parts.append(
                f"For a rain observer at r = R(1 + {eps:.0e}) the thesis's pipeline has median "
                f"error [{ht['summary']['error_rad']['all']['median']:.1e} rad]"
                f"(data/horizon.json) (the horizon artefact, §5.2), sigma "
                f"{hs['summary']['error_rad']['all']['median']:.1e} rad."
            )
    if geo is not None:
        rk4 = max(e["max"] for ray in geo["rays"] for k, e in ray["error"].items()
                  if k == "rk4 pi/100")  # fmt: skip
        parts.append(
            f"The thesis's RK4 at step pi/100 stays within [{rk4:.1e}](data/geodesics.json) "
            "in u along typical geodesics."
        )
    if sweep is not None:
        parts.append(f"The work-precision front is [{', '.join(sweep['pareto_p99'])}]"
                     "(data/sweep.json).")  # fmt: skip
    if timing is not None and timing["configs"]:
        best = min(timing["configs"].items(), key=lambda kv: kv[1]["frame_ms"])
        parts.append(
            f"The fastest frame at {timing['width']}x{timing['height']} is [{best[0]}, "
            f"{best[1]['frame_ms']:.1f} ms](data/timing.json) on "
            f"{timing['provenance']['device']} against the {timing['budget_ms']:g} ms budget."
        )
    return " ".join(parts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m reports", description=__doc__)
    ap.add_argument(
        "--data",
        default="reports/out/report-data",
        help="folder with the harness's compare/, sweep/, horizon/, ... results",
    )
    ap.add_argument("--run", default="report", help="name of the run: reports/out/<run>/")
    ap.add_argument("--out-root", default="reports/out")
    args = ap.parse_args(argv)
    if not args.run or "/" in args.run or args.run.startswith("."):
        print(f"error: --run must be a plain folder name, got {args.run!r}.", file=sys.stderr)
        return 2
    out = os.path.join(args.out_root, args.run)
    try:
        m = build(args.data, out)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(
        f"{len(m['figures'])} figure files, {len(m['tables'])} table files; "
        f"wrote {out}/index.md, index.html"
    )
    return 0
