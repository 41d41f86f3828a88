"""`conformance --renderer M:O [--rays NAME] [--require TIER]`: a renderer's `deflection`
against a versioned, checksummed ray set committed with the suite (benchmarks/conformance/
<name>.csv and its manifest <name>.json): rays across every regime (`benchmarks._rayset`),
each with its exact answer (the mpmath formulation at 40 digits, so exact to float64) and the
elliptic reference's certified error bound (`reference.uncertainty`, inf where the ray's fate
itself is not certain). Sets: "rays-v1" (2,064 rays, seven regimes, issue 18; frozen: its
sha256 is what users pinned) and "rays-v2" (the default: rays-v1's groups, then static
observers near the hole with the sky at infinity and rays within 4 ulps of the shadow's edge).
Per regime: the fate confusion, statistics of the landing-angle error (|dphi - dphi_ref|
folded into [0, pi]: where the landing points lie apart), and the tier met: a regime meets a
tier when no status differs on a ray whose fate the reference certifies and every ray's error
is within the tier's tolerance plus the reference's own bound on that ray (so a float64
renderer as good as the reference meets "reference", even on rays 1e-12 from the shadow's
edge, whose answer moves by 1e-4 when alpha moves by one ulp). Rays whose fate the reference
cannot certify (bound inf) are counted apart ("uncertain") and excused. A renderer declines a
call's rays by raising `benchmarks.renderers.Declined`; any other exception is an error. Exit
1 when a regime the renderer takes misses the required tier, or a call fails. `--write-set`
(maintainers) regenerates a set other than rays-v1. conformance.json, conformance.csv."""

import csv
import hashlib
import io
import json
import math
import os
import sys

import numpy as np

import diskio
import reference
import scene as sc
from scene import Status

from .. import _rayset, renderers
from ..harness import _metrics as metrics
from ..harness._catalogue import BENCHMARKS_DIR
from ..harness._output import write_results

SET_DIR = os.path.join(BENCHMARKS_DIR, "conformance")  # package data
# name -> (version, generator): each set is `generator(np.random.default_rng(SEED), 0,
# fraction=FRACTION)`, traced as `write_set` traces it
SETS = {"rays-v1": (1, _rayset.rays), "rays-v2": (2, _rayset.rays_v2)}
SET_NAME = "rays-v2"  # the default
FROZEN = ("rays-v1",)  # written by earlier code (its bounds predate the fate flag): kept as is
SEED, FRACTION = 18, 0.2  # the sets' generator: ~2,000 rays over 234 groups (v1)
# Tolerances (rad) of the tiers, loosest first: "shader", the accuracy of the published
# table shaders (issue 18's figure; bruneton2020 measured here: <= 2.9e-4 rad at 2-20 R);
# "table", what a float32 table read with care reaches (the sigma table's median is 1e-6,
# its tail 1e-5 near the edge); "reference", a float64 solution (the elliptic reference's
# bound is <= 6e-10 where dphi < 4 pi, plus its per-ray bound elsewhere).
TIERS = {"shader": 1e-3, "table": 1e-5, "reference": 1e-10}
COLUMNS = (
    "id", "regime", "observer", "r_start", "r_obs", "r_sphere", "alpha",
    "status", "dphi", "uncertainty_rad",
)  # fmt: skip


DISK_SET_NAMES = ("disk-v1",)  # the disk crossing sets (`_disk_conformance.DISK_SETS`)


def _known() -> list:
    """Every set's name: the deflection sets (SETS) and the disk crossing sets."""
    return sorted(SETS) + list(DISK_SET_NAMES)


def _f(v) -> str:
    return "" if v is None else repr(float(v))


def write_set(folder=SET_DIR, name=SET_NAME) -> dict:
    """Regenerate a ray set (deterministic: seed SEED, FRACTION of the certification's
    groups): CSV rows in COLUMNS, then the manifest with the CSV's sha256. The frozen sets
    (FROZEN) are refused: a changed set is a new version."""
    if name not in SETS:
        raise ValueError(f"--rays: unknown conformance set {name!r}; known: {_known()}.")
    if name in FROZEN and folder == SET_DIR:
        raise ValueError(
            f"{name} is frozen (its sha256 is what users pinned): add a new version to "
            "benchmarks.commands._conformance.SETS instead."
        )
    version, generator = SETS[name]
    rng = np.random.default_rng(SEED)
    groups = generator(rng, 0, fraction=FRACTION)
    rows, rid = [], 0
    for kind in ("canonic", "rain", "fall"):
        mine = [g for g in groups if g[1] == kind]
        alpha = np.concatenate([g[5] for g in mine])
        r = np.concatenate([np.full(len(g[5]), g[3]) for g in mine])
        r_sph = np.concatenate([np.full(len(g[5]), g[4]) for g in mine])
        rst = (
            np.concatenate([np.full(len(g[5]), g[2]) for g in mine])
            if sc.radial_kind(kind).needs_r_start
            else None
        )
        kw = {"observer": kind, "r_start": rst}
        st, dp = reference.deflection(alpha, r, r_sph, formulation="mpmath", digits=40, **kw)
        bound = reference.uncertainty(alpha, r, r_sph, **kw)
        regime = np.concatenate([[g[0]] * len(g[5]) for g in mine])
        for j in range(alpha.size):
            on = int(st[j]) == Status.SPHERE
            rows.append(
                (rid, regime[j], kind, _f(None if rst is None else rst[j]), _f(r[j]),
                 _f(r_sph[j]), _f(alpha[j]), int(st[j]), _f(dp[j] if on else 0.0),
                 _f(bound[j]))
            )  # fmt: skip
            rid += 1
    digest = write_rows(folder, name, COLUMNS, rows)
    counts = {}
    for row in rows:
        counts[row[1]] = counts.get(row[1], 0) + 1
    fates = {s.name: sum(1 for row in rows if row[7] == int(s)) for s in Status}
    manifest = {
        "name": name,
        "version": version,
        "file": f"{name}.csv",
        "sha256": digest,
        "rays": len(rows),
        "regimes": counts,
        "fates": fates,
        "generator": {
            "module": f"benchmarks._rayset.{generator.__name__}",
            "seed": SEED,
            "fraction": FRACTION,
        },
        "truth": "reference.deflection(formulation='mpmath', digits=40): exact to float64",
        "uncertainty": "reference.uncertainty: the elliptic reference's certified bound (rad); "
        "inf where the ray's fate is not certain (|b - b_c| within rounding)",
        "units": "G = c = 1, R = 1; alpha rad (viewing direction to the direction of the "
        "centre, rest space), dphi rad (windings included), r_sphere inf = infinity",
        "provenance": diskio.provenance(),
    }
    diskio.write_json(os.path.join(folder, f"{name}.json"), manifest)
    return manifest


def write_rows(folder, name, columns, rows) -> str:
    """<folder>/<name>.csv written atomically (a header of columns, then the rows); returns
    the file's sha256 (hex), the manifest's."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    w.writerows(rows)
    text = buf.getvalue()
    diskio.write_text(os.path.join(folder, f"{name}.csv"), text)
    return hashlib.sha256(text.encode()).hexdigest()


def read_checked(folder, name, write_hint) -> tuple:
    """(manifest, the CSV's rows as dicts) of the set `name` in folder, the CSV checked
    against the manifest's sha256; a ValueError naming what is missing or changed
    (write_hint: how to regenerate it)."""
    try:
        with open(os.path.join(folder, f"{name}.json")) as f:
            manifest = json.load(f)
        with open(os.path.join(folder, manifest["file"]), "rb") as f:
            raw = f.read()
    except (OSError, json.JSONDecodeError, KeyError) as e:
        raise ValueError(
            f"the conformance set in {folder!r} is missing or unreadable: {e}"
        ) from None
    digest = hashlib.sha256(raw).hexdigest()
    if digest != manifest["sha256"]:
        raise ValueError(
            f"the conformance set {manifest['file']!r} does not match its manifest (sha256 "
            f"{digest[:16]}..., manifest {manifest['sha256'][:16]}...): it was changed; "
            f"regenerate it with `{write_hint}`."
        )
    return manifest, list(csv.DictReader(io.StringIO(raw.decode())))


def load_set(folder=SET_DIR, name=SET_NAME) -> tuple:
    """(manifest, columns as numpy arrays) of the set `name`, the CSV checked against the
    manifest's sha256."""
    if name not in SETS:
        raise ValueError(f"--rays: unknown conformance set {name!r}; known: {_known()}.")
    manifest, rows = read_checked(folder, name, "conformance --write-set")
    num = ("r_obs", "r_sphere", "alpha", "dphi", "uncertainty_rad")
    cols = {k: np.array([float(r[k]) for r in rows]) for k in num}
    cols["r_start"] = np.array([float(r["r_start"]) if r["r_start"] else np.nan for r in rows])
    cols["status"] = np.array([int(r["status"]) for r in rows], np.int64)
    for k in ("regime", "observer"):
        cols[k] = np.array([r[k] for r in rows])
    return manifest, cols


def landing_error(dphi, ref) -> np.ndarray:
    """The angle between the landing points of two swept angles in one orbital plane:
    |dphi - ref| folded into [0, pi]."""
    return metrics.folded_angle(np.asarray(dphi, np.float64) - ref)


def _groups(cols, regime):
    """The calls of one regime: rays of one observer kind and one sky sphere, on one side of
    the horizon and of the sphere, share a call (a renderer declines what it cannot take per
    call, by raising `renderers.Declined`, and keeps the rest of the regime)."""
    m = cols["regime"] == regime
    side = {"kind": cols["observer"], "r_sph": cols["r_sphere"], "out": cols["r_obs"] > 1.0,
            "below": cols["r_obs"] < cols["r_sphere"]}  # fmt: skip
    keys = sorted({
        (k, float(r_sph), bool(o), bool(b))
        for k, r_sph, o, b in zip(side["kind"][m], side["r_sph"][m], side["out"][m],
                                  side["below"][m], strict=True)
    }, key=repr)  # fmt: skip
    for kind, r_sph, outside, below in keys:
        sel = m & (side["kind"] == kind) & (side["r_sph"] == r_sph)
        sel &= (side["out"] == outside) & (side["below"] == below)
        label = (
            f"{kind}, r_sphere {r_sph:g} {'outside' if below else 'inside'} the observer, "
            f"{'outside' if outside else 'inside'} the horizon"
        )
        yield str(kind), label, sel


def _call(rend, cols, kind, m):
    """One deflection call on the rays m: (status, dphi) checked for shape and codes, or a
    RendererError."""
    n = int(m.sum())
    rst = cols["r_start"][m] if sc.radial_kind(kind).needs_r_start else None
    kw = {"observer": kind, "R": 1.0, "r_start": rst}
    st, dp = rend.deflection(cols["alpha"][m], cols["r_obs"][m], cols["r_sphere"][m], **kw)
    st, dp = np.asarray(st), np.asarray(dp, np.float64)
    if st.shape != (n,) or dp.shape != (n,):
        raise renderers.RendererError(
            f"deflection returned shapes {st.shape}, {dp.shape} for {n} rays"
        )
    if not np.all(np.isin(st, [int(s) for s in Status])):
        bad = sorted(set(st.tolist()) - {int(s) for s in Status})
        raise renderers.RendererError(f"unknown status codes {bad}")
    return st, dp


def score(rend, cols) -> dict:
    """Per regime: rays; the calls declined, grouped by reason ({reason: [call labels]}), and
    the rays they held; the calls that failed; the confusion over the rays taken; the status
    mismatches on rays whose fate the reference certifies, and apart the rays it cannot
    (bound inf: "uncertain") and their mismatches; error statistics over the certain rays
    SPHERE in both; the tier met (`_groups`: one deflection call per kind, sphere and side)."""
    out = {}
    n_codes = len(Status)
    for regime in dict.fromkeys(cols["regime"].tolist()):
        declined, errors, rays, rays_declined = {}, [], 0, 0
        cm = np.zeros((n_codes,) * 2, int)
        errs, allow, taken, mism, unc, unc_mism = [], [], 0, 0, 0, 0
        for kind, label, m in _groups(cols, regime):
            n = int(m.sum())
            rays += n
            try:
                st, dp = _call(rend, cols, kind, m)
            except renderers.Declined as e:
                declined.setdefault(str(e) or "declined (no reason given)", []).append(label)
                rays_declined += n
                continue
            except Exception as e:
                errors.append(f"{label}: {renderers.decline_hint(e)}")
                continue
            taken += n
            ref_st, bound = cols["status"][m], cols["uncertainty_rad"][m]
            uncertain = ~np.isfinite(bound)  # the reference cannot certify the fate
            cm += metrics.confusion(ref_st, st)
            differ = st != ref_st
            mism += int(np.sum(differ & ~uncertain))
            unc += int(uncertain.sum())
            unc_mism += int(np.sum(differ & uncertain))
            # errors on the rays whose fate the reference certifies (an uncertain ray's answer
            # may belong to either fate: it is counted, not scored)
            both = (ref_st == Status.SPHERE) & (st == Status.SPHERE) & ~uncertain
            e = landing_error(dp[both], cols["dphi"][m][both])
            e = np.where(np.isfinite(e), e, math.pi)  # a NaN angle is the worst error
            errs.append(e)
            allow.append(bound[both])
        e = np.concatenate(errs) if errs else np.zeros(0)
        a = np.concatenate(allow) if allow else np.zeros(0)
        tier = None
        if taken and not errors and mism == 0:
            for name, tol in sorted(TIERS.items(), key=lambda kv: kv[1]):  # tightest first
                if np.all(e <= tol + a):
                    tier = name
                    break
        out[regime] = {
            "rays": rays,
            "declined": declined,
            "rays_declined": rays_declined,
            "errors": errors,
            "rays_taken": taken,
            "status_mismatches": mism,
            "uncertain_rays": unc,
            "uncertain_mismatches": unc_mism,
            "confusion": cm.tolist(),
            "error_rad": metrics.stats(e),
            "tier": tier,
        }
    return out


def declined_text(declined: dict) -> str | None:
    """The declined calls of a regime, grouped by reason, complete: "reason [n calls]; ..."."""
    if not declined:
        return None
    return "; ".join(f"{r} [{len(labels)} call{'s' * (len(labels) != 1)}]"
                     for r, labels in declined.items())  # fmt: skip


def untaken_line(r, taken) -> str | None:
    """The printed line of a regime (or regime and order) none of whose calls was taken (r[taken]
    is 0): its first error, or its first reason and how many more; None when some was taken."""
    if r[taken]:
        return None
    if r["errors"]:
        return f"ERROR in {len(r['errors'])} call(s): {_short(r['errors'][0])}"
    n = len(r["declined"])
    more = f" (+{n - 1} more reason{'s' * (n > 2)})" if n > 1 else ""
    return f"not supported: {_short(next(iter(r['declined'])))}{more}"


def _line(r, fmt) -> str:
    """One printed line of a regime (the reasons and errors in full are in the JSON/CSV)."""
    if (untaken := untaken_line(r, "rays_taken")) is not None:
        return untaken
    what = (
        f"mismatches {r['status_mismatches']:3d}  median {fmt(r['err_median_rad'])}  "
        f"p99 {fmt(r['err_p99_rad'])}  max {fmt(r['err_max_rad'])}  tier {r['tier'] or '-'}"
    )
    if r["uncertain_rays"]:
        what += f"  (uncertain fate: {r['uncertain_rays']}, {r['uncertain_mismatches']} differ)"
    if r["rays_declined"]:
        what += f"  (declined {r['rays_declined']} rays in {r['declined_calls']} calls)"
    if r["errors"]:
        what += f"  ERROR in {len(r['errors'])} call(s): {_short(r['errors'][0])}"
    return what


def _short(text, n=70) -> str:
    return text if len(text) <= n else text[: n - 3] + "..."


def renderers_for(args) -> dict:
    """The renderers a conformance run scores ({name: renderer}), after checking --require
    and that some renderer is named (both sets' runs)."""
    if args.require is not None and args.require not in TIERS:
        raise ValueError(f"--require must be one of {list(TIERS)}, got {args.require!r}.")
    names = list(args.config or []) + list(args.renderer or [])
    if not names:
        raise ValueError("conformance needs --renderer M:O (or --config NAME).")
    return renderers.resolve(names, args.set)


def run(args) -> int:
    set_name = getattr(args, "rays", None) or SET_NAME
    if args.write_set:
        m = write_set(name=set_name)
        print(f"wrote {m['rays']} rays to {SET_DIR}/{m['file']} (sha256 {m['sha256'][:16]}...)")
        return 0
    rends = renderers_for(args)
    manifest, cols = load_set(name=set_name)
    doc = {"set": manifest, "tiers": TIERS, "renderers": {}}
    failed, rows = [], []
    for name, rend in rends.items():
        if not callable(getattr(rend, "deflection", None)):
            print(f"{name}: not supported, the renderer has no deflection(...)")
            doc["renderers"][name] = {
                "identity": renderers.identity(rend),
                "declined": "no deflection",
            }
            continue
        per = score(rend, cols)
        doc["renderers"][name] = {"identity": renderers.identity(rend), "regimes": per}
        order = list(TIERS)  # loosest first
        for regime, r in per.items():
            st = r["error_rad"]
            rows.append({
                "renderer": name, "renderer_version": rend.version, "regime": regime,
                "rays": r["rays"], "rays_taken": r["rays_taken"],
                "rays_declined": r["rays_declined"], "declined_calls":
                sum(len(v) for v in r["declined"].values()),
                "declined": declined_text(r["declined"]),
                "errors": "; ".join(r["errors"]) or None,
                "status_mismatches": r["status_mismatches"],
                "uncertain_rays": r["uncertain_rays"],
                "uncertain_mismatches": r["uncertain_mismatches"],
                "err_median_rad": st["median"], "err_p99_rad": st["p99"], "err_max_rad": st["max"],
                "tier": r["tier"],
            })  # fmt: skip
            rows[-1]["_declined"] = r["declined"]
            if r["errors"]:
                failed.append(f"{name} {regime}: {r['errors'][0]}")
            elif args.require and r["rays_taken"]:
                ok = r["tier"] is not None and order.index(r["tier"]) >= order.index(args.require)
                if not ok:
                    failed.append(
                        f"{name} {regime}: tier {r['tier'] or '- (none met)'} < required "
                        f"{args.require}"
                    )
    public = [{k: v for k, v in r.items() if not k.startswith("_")} for r in rows]
    write_results(args.out, "conformance", doc, public, say=False)
    from ..harness._compare import fmt

    print(
        f"conformance set {manifest['name']} ({manifest['rays']} rays, sha256 "
        f"{manifest['sha256'][:12]}...)"
    )
    for r in rows:
        r = dict(r, declined=r["_declined"], errors=[e for e in (r["errors"] or "").split("; ")
                                                      if e])  # fmt: skip
        print(f"{r['renderer']:14s} {r['regime']:18s} {r['rays']:5d} rays  {_line(r, fmt)}")
    for f in failed:
        print(f"NONCONFORMING {f}", file=sys.stderr)
    print(f"wrote {args.out}/conformance.json, conformance.csv (every reason and error in full)")
    return 1 if failed else 0
