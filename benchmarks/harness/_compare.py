"""The report of compared frames (`compare`, `score`, and the commands that compare frames on
the way): compare.json, compare.csv and the printed table, one row per (frame, renderer) from
`harness._core.compare_frame`. Each row also says how well its truth is known: the
reference's actual error on sampled pixels checked through mpmath (`_truth.reference_check`,
ref_check_*)."""

from . import _core as hz
from ._output import write_results


def fmt(v):
    """A table cell: None as "-", floats in 2-digit scientific notation."""
    if v is None or v == "":
        return "-"
    if isinstance(v, float):
        return f"{v:.1e}"
    return str(v)


def _ms(seconds):
    return None if seconds is None else round(1e3 * seconds, 3)


def _print_table(rows):
    cols = (
        "frame",
        "config",
        "err_all_median",
        "err_all_p99",
        "err_all_max",
        "err_edge_p99",
        "misclassified",
        "dE2000_p99",
        "ref_check_max_rad",
        "render_ms",
    )
    print("  ".join(f"{c:>14s}" for c in cols))
    for r in rows:
        if r.get("refused"):  # the reason in full (it says what the renderer cannot take)
            print(f"{r['frame']:>14s}  {r['config']:>14s}  not supported, {r['refused']}")
            continue
        if r.get("error"):  # in full (it names what to fix)
            print(f"{r['frame']:>14s}  {r['config']:>14s}  ERROR {r['error']}")
            continue
        cells = (fmt(r.get(c)) if c != "render_ms" or r.get(c) is None else f"{r[c]:.1f}"
                 for c in cols)  # fmt: skip
        print("  ".join(f"{v:>14s}" for v in cells))


def _print_disk_table(rows):
    """The disk's rows by crossing order (frames of disk scenes only): |dr|/r, the azimuth's
    error (rad), the pixels on the disk in one render only, the order's flux against the
    reference's, and the pixels whose visible order differs."""
    disk = [r for r in rows if "disk_order_mismatch" in r]
    if not disk:
        return
    cols = ("frame", "config", "k", "r_rel_median", "r_rel_p99", "r_rel_max", "az_p99_rad",
            "hit_mismatch", "flux_rel", "order_mismatch")  # fmt: skip
    print("disk, by crossing order k:")
    print("  ".join(f"{c:>14s}" for c in cols))
    for r in disk:
        k = 0
        while f"disk_k{k}_hit_mismatch" in r:
            p = f"disk_k{k}_"
            cells = (r["frame"], r["config"], str(k), fmt(r[p + "radius_rel_all_median"]),
                     fmt(r[p + "radius_rel_all_p99"]), fmt(r[p + "radius_rel_all_max"]),
                     fmt(r[p + "azimuth_all_p99"]), fmt(r[p + "hit_mismatch"]),
                     fmt(r[p + "flux_rel"]), fmt(r["disk_order_mismatch"]))  # fmt: skip
            print("  ".join(f"{v:>14s}" for v in cells))
            k += 1


def report(out_dir, results, store, cmd) -> int:
    """<cmd>.json, <cmd>.csv and the printed table of compared frames (compare, score)."""
    rows = [
        hz.flat_row(
            {
                "scene": r["scene"],
                "frame": r["frame"],
                "config": r["config_name"],
                "renderer_version": r["renderer"]["version"],
                "refused": r["refused"],
                "error": r["error"],
                "render_ms": _ms(r.get("render_warm_s")),
                "render_first_ms": _ms(r.get("render_s")),
            },
            r["summary"],
        )
        for r in results
    ]
    doc = {
        "format_version": hz.FORMAT_VERSION,
        "results": results,
    }
    write_results(out_dir, cmd, doc, rows, say=False)
    _print_table(rows)
    _print_disk_table(rows)
    errors = sum(1 for r in results if r["error"])
    print(
        f"{store.computed} computed, {store.reused} reused"
        + (f", {errors} frame(s) with a renderer error (listed above)" if errors else "")
        + f"; wrote {out_dir}/{cmd}.json, {cmd}.csv"
        + (", maps/" if cmd == "compare" else "")
    )
    return 0
