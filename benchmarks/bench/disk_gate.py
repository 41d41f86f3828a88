"""The disk's Newton gate against the closed form's actual error (issue 31; `make bench`): why
the near views take the Newton step at most of their first crossings.

For each disk catalogue view at --width x --height, the first crossing of every ray that the
closed form decides (not the nearly radial rays, not those past the ray's end): the closed
form's rounding bound (`analytic.closed_error`, what `reference._disk._disk_gate` compares
with 8 eps |u|) and its actual error (its distance from x after two Newton steps), both in
eps |u|. Per view: the share of crossings whose actual error and whose bound exceed each gate
in GATES, their median, p90, p99 and max, the crossings where the actual error exceeds the
bound (must be none), and the largest actual error where the step is skipped at the gate of
8. Writes <out>/disk_gate.json.

Read it as: the step is taken where the bound exceeds the gate; where the actual error is far
below the bound, a tighter bound would spare the step, but where the bound's floor (the form's
own rounding, 3 eps (|x_a| + |x - x_a|)) exceeds the gate, no tighter bound can
(docs/performance.md, "fifth session")."""

import argparse
import dataclasses
import os

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

import diskio  # noqa: E402
import reference  # noqa: E402
import scene as sc  # noqa: E402

from ..harness._catalogue import SCENE_DIR  # noqa: E402

GATES = (8, 64, 1024)  # in eps |u|; 8 is the reference's (`reference._disk._disk_gate`)


def _pct(v):
    if not v.size:
        return None
    p = np.percentile(v, [50, 90, 99])
    return {"median": float(p[0]), "p90": float(p[1]), "p99": float(p[2]), "max": float(v.max())}


def view(name, width, height):
    """The row of one disk catalogue view (module docstring)."""
    s = sc.load(os.path.join(SCENE_DIR, "disk", f"{name}.toml"))
    s = dataclasses.replace(s, camera=dataclasses.replace(s.camera, width=width, height=height))
    actual, bound = reference.first_crossing_errors(s)
    skipped = bound <= GATES[0]
    return {
        "crossings": int(actual.size),
        "actual_above": {str(g): float(np.mean(actual > g)) for g in GATES},
        "bound_above": {str(g): float(np.mean(bound > g)) for g in GATES},
        "actual_eps_u": _pct(actual),
        "bound_eps_u": _pct(bound),
        "bound_exceeded": int(np.sum(actual > bound)),
        "max_actual_where_skipped": float(actual[skipped].max()) if skipped.any() else None,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench.disk_gate")
    ap.add_argument("--out", default="reports/out/bench")
    ap.add_argument("--width", type=int, default=480)
    ap.add_argument("--height", type=int, default=270)
    args = ap.parse_args(argv)
    diskio.check_out_dir(args.out)
    names = sorted(f[:-5] for f in os.listdir(os.path.join(SCENE_DIR, "disk"))
                   if f.endswith(".toml"))  # fmt: skip
    rows = {}
    for name in names:
        r = rows[name] = view(name, args.width, args.height)
        print(f"{name:12s} {r['crossings']:7d} crossings: step at {r['bound_above']['8']:.1%} "
              f"(actual > 8 eps|u| {r['actual_above']['8']:.1%}; bound > 1024 "
              f"{r['bound_above']['1024']:.1%}); bound exceeded {r['bound_exceeded']}",
              flush=True)  # fmt: skip
    doc = {"provenance": diskio.provenance(), "width": args.width, "height": args.height,
           "gates_eps_u": list(GATES), "views": rows}  # fmt: skip
    path = os.path.join(args.out, "disk_gate.json")
    diskio.write_json(path, doc)
    print(f"wrote {path}")
    return 0 if all(r["bound_exceeded"] == 0 for r in rows.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
