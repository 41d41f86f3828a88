"""The CI regression gate for integrator changes (README, "Regression gate").

Baselines, one JSON per fast-path configuration under `benchmarks/baselines/`, hold for
every catalogue frame at CI size: the scene hash, the reference's status counts, the
fast path's confusion matrix against the reference, and the landing-error statistics. The gate
recomputes them and fails, naming scene and metric, when

- a status changes: the reference's own status counts differ at all (float64: a pixel's
  status is deterministic at fixed versions, and no pixel of the catalogue at CI size lies
  within rounding of the shadow's edge, where `reference.uncertainty` would call its fate
  uncertain and another CPU might decide it otherwise: `make test` checks the counts one
  ISA level down too), or the confusion matrix moves by more than
  2 n (the sum of its entries' absolute changes), n the pixels whose status differs between
  the configuration and the same configuration in float64 (`own_rounding`): those are
  decided by rounding, which differs between machines; n = 0 for sigma, so there any change
  fails; the thesis at 1e4 R has hundreds (float32 arccos near the direction of centre);
- an error statistic s grows beyond base * (1 + rel) + abs, where
  abs = 1e-6 rad: float32 landing points carry ~20 rounded operations, each <= 6e-8 rad
  (half an ulp of a unit vector's component), so a platform's different fusion or FMA choice
  moves a pixel's error by up to ~20 * 6e-8 = 1.2e-6 in the worst case, ~3e-7 typically;
  rel = 0.02 for median and p90 (averages over hundreds of pixels at CI size) and 0.10 for
  p99, p99.9 and max (a handful of pixels near the shadow edge, where the logarithmic
  divergence of dphi amplifies the same rounding by up to 1/|sigma - sigma*|);
  plus, for a configuration below float64, 2 r, where r is the same statistic of the
  configuration's own rounding error on the machine that runs the gate: per pixel the angle
  between its landing point and that of the same configuration in float64 (same table, same
  interpolation; `own_rounding`). Rounding differs between machines (XLA CPU's vector
  width and FMA contraction follow the CPU), and near the critical ray the sigma table's
  graded map and the thesis's arccos amplify a few ulp into 1e-6..1e-3 rad, so a pixel's
  error may move by up to r_base + r_new between the machine that wrote the baseline and
  the one checking it; 2 r stands for that sum (the same sensitivity on both). For max the
  bound is rigorous per pixel; for the quantiles it assumes the largest rounding errors sit
  where the largest errors do (both at the critical ray). Measured: the unchanged gate
  failed 8 sigma checks when baselines written on an AVX-512 machine were checked on an
  AVX2 one (p90 of horizon-in-1e-2 5.1e-6 -> 7.7e-6 rad, tails +14..16%); with the 2 r
  term they pass, as do AVX2 baselines checked under --xla_cpu_max_isa=SSE4_2;
- the frequency ratio's relative error (scenes with sky.shift = "doppler") grows beyond
  base * (1 + rel) + G_ABS, rel as for the landing error, G_ABS = 1e-6 (below);
- a scene's definition changed (hash), or a frame is missing: rerun with --update;
- on a disk frame (the disk catalogue's, "disk/<name>"), the disk's summary by crossing order
  moved beyond its tolerances (`_regress_disk`, derived there as these are).

`--update` is the only way baselines are written; it refuses a frame holding pixels whose
reference fate is not certain (`uncertain_fates`), whose statuses another CPU may decide
otherwise."""

import dataclasses
import json
import os
import sys

import numpy as np

import diskio
import fastpath
import reference
from scene import Status

from .. import renderers
from ..harness import _catalogue as cat
from ..harness import _core as hz
from ..harness import _metrics as metrics
from ..harness._catalogue import BENCHMARKS_DIR
from ..harness._output import write_results
from ._regress_disk import check_disk, disk_rounding, near_disk_edges

CI_SIZE = (48, 27)
DEFAULT_BASELINES = os.path.join(BENCHMARKS_DIR, "baselines")  # package data
TOLERANCES = {  # metric: (rel, abs rad); derivation in the module docstring
    "median": (0.02, 1e-6),
    "p90": (0.02, 1e-6),
    "p99": (0.10, 1e-6),
    "p99.9": (0.10, 1e-6),
    "max": (0.10, 1e-6),
}


def _baseline_path(baselines, name):
    return os.path.join(baselines, f"{name}.json")


def load_baseline(path) -> dict:
    """A baseline file, checked for the format this harness writes."""
    try:
        with open(path) as f:
            b = json.load(f)
    except FileNotFoundError:
        raise ValueError(
            f"no baseline {path!r}: create it with `python -m benchmarks regress --update`."
        ) from None
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"baseline {path!r} is unreadable or not JSON: {e}") from None
    v = b.get("format_version") if isinstance(b, dict) else None
    if v != hz.FORMAT_VERSION:
        raise ValueError(
            f"baseline {path!r} has format_version {v!r}; this harness reads "
            f"{hz.FORMAT_VERSION}: it was written by an incompatible version, regenerate it "
            "with `python -m benchmarks regress --update`."
        )
    for k in ("config", "size", "frames"):
        if k not in b:
            raise ValueError(f"baseline {path!r} lacks the field {k!r}; regenerate it.")
    return b


def own_rounding(s, cfg, fast=None) -> dict:
    """A built-in renderer's (or a FastConfig's) own rounding on frame s, from one render of
    its configuration and one of it in float64 (the same table and interpolation):

    - rounding_rad: statistics (`_metrics.stats`) over pixels SPHERE in both of the angle
      between their landing points;
    - rounding_statuses: pixels whose status differs between the two, statuses decided by
      rounding (the thesis's float32 arccos near the direction of centre far away, psi
      quantised in steps of ~3.5e-4 rad, decides dozens at 1e4 R and 48x27).

    None and 0 for float64 configurations (their rounding is far below the gate's 1e-6 rad),
    where either refuses the scene, and for renderers other than the built-ins (the gate
    knows no float64 twin of theirs). fast: the configuration's render of s when the caller
    has it (the gate's compare_frame made it), else rendered here."""
    none = {"rounding_rad": None, "rounding_statuses": 0}
    if isinstance(cfg, renderers.FastRenderer):
        cfg = cfg.config
    if not isinstance(cfg, fastpath.FastConfig):  # no float64 twin known: no 2 r term
        return none
    if cfg.dtype == "float64" or not fastpath.reads_table(cfg):  # "exact" computes in float64
        return none
    if fast is None:
        fast, _ = hz.fast_result(s, cfg)
    f64, _ = hz.fast_result(s, dataclasses.replace(cfg, dtype="float64"))
    if fast is None or f64 is None:
        return none
    S = int(Status.SPHERE)
    st, st64 = np.asarray(fast.status), np.asarray(f64.status)
    both = (st == S) & (st64 == S)
    r = metrics.angular_error(fast.landing, f64.landing, both)
    out = {"rounding_rad": metrics.stats(r[both]), "rounding_statuses": int(np.sum(st != st64))}
    if getattr(s, "disk", None) is not None:  # the disk's r and m (_regress_disk)
        out["disk_rounding"] = disk_rounding(s, fast, f64)
    return out


def uncertain_fates(s) -> int:
    """Pixels of frame s whose reference bound is inf (`reference.uncertainty`: the fate not
    certain, or the bound unknown), and on a disk scene those with a crossing within
    `_regress_disk.EDGE_MARGIN` of the disk's edges; `--update` refuses frames with any (the
    gate keeps the reference's statuses and crossings on the disk exact, and such a pixel's
    is the CPU's to decide)."""
    res = reference.render(s, uncertainty=True)
    n = int(np.sum(~np.isfinite(np.asarray(res.uncertainty))))
    return n + (near_disk_edges(s, res) if getattr(s, "disk", None) is not None else 0)


# g's relative error may move by this much between machines: a float32 g is ~10 rounded
# operations of relative 6e-8 (half an ulp) on terms that, where cancellation sets in, the
# momenta's float64 per-frame coefficients keep O(1): 10 x 6e-8 = 6e-7, rounded up.
G_ABS = 1e-6


def check_frame(scene, name, base, new) -> list:
    """Failure messages (empty when it passes) for one frame of one configuration. The
    tolerance of each error statistic includes 2 r from new["rounding_rad"] when present
    (module docstring)."""
    fails = []
    where = f"scene {scene!r}, config {name!r}"
    if base["scene_hash"] != new["scene_hash"]:
        return [
            f"{where}: the scene changed (hash {base['scene_hash']} -> {new['scene_hash']}); "
            "its baseline no longer applies: rerun with --update"
        ]
    if new.get("error"):
        return [f"{where}: the renderer failed: {new['error']}"]
    if base["refused"] != new["refused"]:
        return [f"{where}: refused changed: {base['refused']!r} -> {new['refused']!r}"]
    if new["summary"] is None:
        return fails
    b, n = base["summary"], new["summary"]
    if b["status_counts_reference"] != n["status_counts_reference"]:
        fails.append(
            f"{where}: metric reference status counts changed: "
            f"{b['status_counts_reference']} -> {n['status_counts_reference']}"
        )
    moved = int(np.abs(np.asarray(b["confusion"]) - np.asarray(n["confusion"])).sum())
    allowed = 2 * int(new.get("rounding_statuses") or 0)
    if moved > allowed:
        fails.append(
            f"{where}: metric status confusion changed (misclassified "
            f"{b['misclassified']} -> {n['misclassified']}; {moved} entries moved, "
            f"{allowed} allowed = 2 x rounding-decided statuses): {b['confusion']} -> "
            f"{n['confusion']}"
        )
    for metric, (rel, ab) in TOLERANCES.items():
        bv = b["error_rad"]["all"][metric]
        nv = n["error_rad"]["all"][metric]
        if bv is None or nv is None:
            if (bv is None) != (nv is None):
                fails.append(f"{where}: metric error {metric} defined-ness changed: {bv} -> {nv}")
            continue
        rounding = (new.get("rounding_rad") or {}).get(metric) or 0.0
        lim = bv * (1 + rel) + ab + 2.0 * rounding
        if nv > lim:
            fails.append(
                f"{where}: metric error {metric} grew from {bv:.3e} to {nv:.3e} rad "
                f"(tolerance {lim:.3e} = base * {1 + rel:g} + {ab:g} + 2 x rounding "
                f"{rounding:.3e})"
            )
    bg, ng = b.get("g_rel"), n.get("g_rel")  # the frequency ratio (sky.shift = "doppler")
    if (bg is None) != (ng is None):
        fails.append(f"{where}: metric g_rel defined-ness changed: {bg is not None} -> "
                     f"{ng is not None}")  # fmt: skip
    elif bg is not None:
        for metric, (rel, _) in TOLERANCES.items():
            bv, nv = bg["all"][metric], ng["all"][metric]
            if bv is None or nv is None:
                if (bv is None) != (nv is None):
                    fails.append(f"{where}: metric g_rel {metric} defined-ness changed")
                continue
            lim = bv * (1 + rel) + G_ABS
            if nv > lim:
                fails.append(
                    f"{where}: metric g_rel {metric} grew from {bv:.3e} to {nv:.3e} "
                    f"(tolerance {lim:.3e} = base * {1 + rel:g} + {G_ABS:g})"
                )
    if "disk" in b or "disk" in n:  # a disk scene: by crossing order (_regress_disk)
        fails += check_disk(where, b.get("disk"), n.get("disk"), new.get("disk_rounding"),
                            TOLERANCES)  # fmt: skip
    return fails


def _mergeable(path, renderer, size):
    """The baseline at path when a subset's update can join it (same size and settings, a
    readable baseline), else None (the update then writes the subset alone)."""
    if not os.path.isfile(path):
        return None
    try:
        old = load_baseline(path)
    except ValueError:
        return None
    if [int(x) for x in old["size"]] != list(size) or config_changes(old["config"], renderer)[0]:
        return None
    return old


def config_changes(base_config, renderer) -> tuple:
    """(diff, added): the settings that differ between a baseline's recorded configuration and
    the renderer's now, {field: (baseline, now)}, and those the baseline does not record that
    are at the default of the renderer's dataclass configuration, {field: value}: a setting
    added to the suite after the baseline was written (FastConfig's study fields of issue 19)
    leaves the baseline valid, since at its default the renderer computes what it did."""
    now = renderers.config_of(renderer) or {}
    b = base_config or {}
    c = getattr(renderer, "config", None)
    defaults = (
        {f.name: f.default for f in dataclasses.fields(c)} if dataclasses.is_dataclass(c) else {}
    )
    # A fastpath.FastConfig's family holds only its own fields; a baseline written when every
    # configuration held all of them (one record) also records the others, each at the
    # default it then had, where it never changed a number (`FastConfig.former_defaults`).
    former = getattr(c, "former_defaults", None) or {}
    renamed = getattr(c, "renamed_fields", None) or {}
    b = {renamed.get(k, k): v for k, v in b.items()}
    diff, added = {}, {}
    for k in sorted(set(b) | set(now)):
        if k not in now and k in former and b[k] == former[k]:
            continue
        if k not in b and k in defaults and now.get(k) == defaults[k]:
            added[k] = now[k]
        elif b.get(k) != now.get(k):
            diff[k] = (b.get(k), now.get(k))
    return diff, added


def regress(
    cfgs: dict,
    *,
    baselines,
    size=None,
    update=False,
    out="reports/out/regress",
    scenes=None,
    progress=False,
):
    """Recompute every catalogue frame (or `scenes`) for each renderer in cfgs (name ->
    renderer, `benchmarks.renderers`) at the baselines' size, and check them against the
    baseline of the same name, <baselines>/<name>.json, or write the baselines
    (update=True). A baseline records the renderer's name, version and settings; a changed
    version is reported in the report's "notes" (the numbers are what the gate checks, so a
    release does not lose its gate), changed settings fail. Returns (failures, report)."""
    bases = {}
    if not update:
        for name in cfgs:
            bases[name] = load_baseline(_baseline_path(baselines, name))
        sizes = {tuple(b["size"]) for b in bases.values()}
        if size is None:
            size = sizes.pop() if len(sizes) == 1 else CI_SIZE
    size = tuple(size or CI_SIZE)
    store = hz.Store(out, fresh=True)  # the gate always recomputes
    cache = os.path.join(out, "reference-cache")
    names = scenes or (cat.names() + cat.disk_names())
    entries = [cat.load(n, width=size[0], height=size[1], disk=True) for n in names]
    failures, frames, notes, rows = [], [], [], []
    renderer_failures, failed_frames, checked, missing, unsure = [], set(), 0, {}, {}
    skip = set()  # renderers whose baseline cannot be compared at all (another size)
    for name, rend in cfgs.items():
        was = (bases.get(name) or {}).get("renderer", {}).get("version")
        if was is not None and was != rend.version:
            notes.append(f"renderer {name!r}: version {was} in the baseline, {rend.version} now")
        if update:
            continue
        base = bases[name]
        if [int(x) for x in base["size"]] != list(size):
            renderer_failures.append(
                f"renderer {name!r}: its baselines are at size {base['size']}, this run at "
                f"{list(size)}: its frames are not checked"
            )
            skip.add(name)
            continue
        diff, added = config_changes(base["config"], rend)
        if diff:  # once per renderer, naming every setting that changed
            changed = ", ".join(f"{k}: {b!r} -> {v!r}" for k, (b, v) in diff.items())
            renderer_failures.append(
                f"renderer {name!r}: settings differ from its baseline's ({changed}); its "
                "frames are still checked below against numbers made with the old settings"
            )
        if added:
            notes.append(
                f"renderer {name!r}: settings newer than its baseline, at their defaults (the "
                f"baseline still applies): {', '.join(f'{k}={v!r}' for k, v in added.items())}"
            )
    new = {name: {} for name in cfgs}
    units = [(e, s, h, n, c) for e, _, s, h in hz.frames(entries) for n, c in cfgs.items()]
    for _e, s, h, name, cfg in hz.progress(units, progress, "regress", len(units)):
        if name in skip:
            continue
        # what the gate judges only: no mpmath check, no reference bound (compare reports them)
        made = {}
        r = hz.compare_frame(store, s, h, name, cfg, 2, cache, gate=True, renders=made)
        rec = {"scene_hash": h, "refused": r["refused"], "summary": r["summary"]}
        if r["error"]:
            rec["error"] = r["error"]
        if r["summary"] is not None:
            rec.update(own_rounding(s, cfg, made.get("fast")))
        new[name][s.name] = rec
        frames.append((s.name, name))
        row = {"frame": s.name, "renderer": name, "refused": r["refused"] or "",
               "error": r["error"] or ""}  # fmt: skip
        if update:
            if s.name not in unsure:
                unsure[s.name] = uncertain_fates(s)
            rows.append(dict(row, result="baseline", failures=0, first_failure=""))
            continue
        checked += 1
        base = bases[name]
        if s.name not in base["frames"]:
            missing.setdefault(name, []).append(s.name)
            failed_frames.add((s.name, name))
            rows.append(dict(row, result="no baseline", failures=1, first_failure=""))
            continue
        else:
            f = check_frame(s.name, name, base["frames"][s.name], rec)
        if f:
            failed_frames.add((s.name, name))
        failures += f
        rows.append(dict(row, result="fail" if f else "pass", failures=len(f),
                         first_failure=f[0] if f else ""))  # fmt: skip
    for name, fr in missing.items():  # once per renderer: a subset's baselines, or new frames
        has = len(bases[name]["frames"])
        renderer_failures.append(
            f"renderer {name!r}: {len(fr)} frame(s) have no baseline ({', '.join(fr[:6])}"
            f"{', ...' if len(fr) > 6 else ''}); its baselines hold {has} frame(s): name "
            "those scenes to check them alone, or add these with --update SCENE..."
        )
    failures = renderer_failures + failures
    prov = diskio.provenance()
    report = {
        "format_version": hz.FORMAT_VERSION,
        "size": list(size),
        "tolerances": TOLERANCES,
        "failures": failures,
        "renderer_failures": renderer_failures,
        "notes": notes,
        "checked": checked,
        "failed_frames": sorted(failed_frames),
        "frames_without_baseline": sorted((f, n) for n, fr in missing.items() for f in fr),
        "frames": frames,
        "results": new,
    }
    if update:
        bad = {f: n for f, n in unsure.items() if n}
        if bad:  # before anything is written
            raise ValueError(
                f"regress --update: {', '.join(f'{f} ({n} px)' for f, n in bad.items())} "
                "hold pixels whose fate the reference cannot certify (reference.uncertainty is "
                "inf there: within rounding of the shadow's edge), which another CPU may "
                "decide otherwise and fail the gate: turn the camera (a degree of yaw) or "
                "change the size; no baseline was written."
            )
        for name, cfg in cfgs.items():
            path = _baseline_path(baselines, name)
            doc = {
                "format_version": hz.FORMAT_VERSION,
                "provenance": prov,
                "config_name": name,
                "renderer": renderers.identity(cfg),
                "config": renderers.config_of(cfg),
                "size": list(size),
                "tolerances": TOLERANCES,
                "frames": new[name],
            }
            old = _mergeable(path, cfg, size) if scenes else None
            if old is not None:
                # a subset updated: its frames replace or join the baseline's, every other
                # frame stays as it was; the provenance of each update is kept beside the
                # original's
                frames_ = dict(old["frames"])
                frames_.update(new[name])
                doc = dict(old, frames=frames_)
                doc["updates"] = list(old.get("updates", [])) + [
                    {"provenance": prov, "frames": sorted(new[name])}
                ]
            diskio.write_json(path, doc)
    write_results(out, "regress", report, rows, say=False, provenance=prov)
    return failures, {"provenance": prov, **report}


def run(args) -> int:
    """`regress [SCENE...] [--update]`: the gate; exit 1 on a regression."""
    cfgs = hz.resolve_renderers(args)
    baselines = args.baselines
    if baselines is None:
        foreign = [n for n, r in cfgs.items() if not isinstance(r, renderers.FastRenderer)]
        if foreign:
            raise ValueError(
                f"renderer(s) {foreign} are not built in: name the folder of their baselines "
                "with --baselines DIR (create them there with --update)."
            )
        baselines = DEFAULT_BASELINES
    failures, report = regress(
        cfgs,
        baselines=baselines,
        size=args.size,
        update=args.update,
        out=args.out,
        scenes=args.scene or None,
        progress=args.progress,
    )
    if args.update:
        print(f"baselines written to {baselines} ({len(report['frames'])} frame(s))")
        return 0
    for n in report["notes"]:
        print(f"note: {n}")
    for f in failures:
        print(f"REGRESSION {f}", file=sys.stderr)
    n, bad = report["checked"], len(report["failed_frames"])
    rfail, nmiss = len(report["renderer_failures"]), len(report["frames_without_baseline"])
    print(
        f"regress: {n} frame x renderer checks, {n - bad} passed, {bad} failed"
        + (f" ({nmiss} of them without a baseline)" if nmiss else "")
        + f"; {len(failures)} failure(s)"
        + (
            f", {rfail} of them renderer-level (settings, size or missing baselines)"
            if rfail
            else ""
        )
        + f"; report {args.out}/regress.json, regress.csv (one row per frame x renderer)"
    )
    return 1 if failures else 0
