"""The `timing` command: ms and fps per frame against the 16 ms budget (`BUDGET_MS`), for
every renderer given (every built-in by default), through `benchmarks.harness._timing`'s helpers.
timing.json, timing.csv."""

import diskio
import fastpath

from .. import renderers
from ..harness import _core as hz
from ..harness._output import write_results
from ..harness._timing import BUDGET_MS, time_renderer


def run(args) -> int:
    """`timing [--scene S] [--config C]... [--renderer M:O]...`: `time_renderer` per renderer
    (every built-in by default); one that declines the scene is listed under "refused" with
    its reason, one that fails under "errors"."""
    cfgs = hz.resolve_renderers(args, default=list(fastpath.configurations()))
    (entry,) = hz.catalogue_entries([args.scene], args.size, disk=True)
    s = entry.frames[0]
    prov = diskio.provenance()
    rows, results, refused, errors = [], {}, {}, {}
    for name, rend in hz.progress(list(cfgs.items()), args.progress, "timing", len(cfgs)):
        ok = rend.supports(s) if callable(getattr(rend, "supports", None)) else True
        if (
            ok is True
            and getattr(s, "disk", None) is not None
            and not isinstance(rend, renderers.FastRenderer)
        ):  # a plug-in's disk comes with the renderer interface's (issue 34)
            ok = (
                f"scene {s.name!r} has a [disk]: the renderer interface does not carry a "
                "plug-in's disk yet (issue 34); timing it would time the sky alone"
            )
        if ok is not True:
            refused[name] = ok
            print(f"{name:18s} not supported, {ok}")
            continue
        if not callable(getattr(rend, "render", None)):
            refused[name] = "the renderer has no render(scene) (deflection only)"
            print(f"{name:18s} not supported, {refused[name]}")
            continue
        try:
            t = time_renderer(rend, s, args.repeats)
        except Exception as e:  # a renderer's failure is its row's, the run goes on
            errors[name] = f"{type(e).__name__}: {e}"
            print(f"{name:18s} ERROR {errors[name]}")
            continue
        t["within_budget"] = t["frame_ms"] <= BUDGET_MS
        t["renderer"] = renderers.identity(rend)
        results[name] = t
        rows.append(
            {
                "config": name,
                "renderer_version": rend.version,
                **{k: v for k, v in t.items() if not k.endswith("runs_ms") and k != "renderer"},
            }
        )
        print(
            f"{name:18s} table {t['table_build_ms']:7.2f} ms  per-pixel {t['shade_ms']:8.2f} ms"
            f"  frame {t['frame_ms']:8.2f} ms [p10 {t['frame_p10_ms']:.1f}, p90 "
            f"{t['frame_p90_ms']:.1f}] = {t['fps']:6.1f} fps "
            f"{'within' if t['within_budget'] else 'over'} {BUDGET_MS:g} ms "
            f"(first calls {t['shade_first_call_s']:.1f} s)"
        )
    out = {
        "format_version": hz.FORMAT_VERSION,
        "scene": entry.name,
        "scene_hash": entry.hashes[0],
        "width": s.camera.width,
        "height": s.camera.height,
        "budget_ms": BUDGET_MS,
        "configs": results,
        "refused": refused,
        "errors": errors,
    }
    write_results(args.out, "timing", out, rows, say=False, provenance=prov)
    print(
        f"device {prov['device']} ({prov['device_kind']}, {prov['local_devices']} local "
        f"device(s)); wrote {args.out}/timing.json, timing.csv"
    )
    return 0
