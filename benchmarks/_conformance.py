"""`conformance --renderer M:O [--require TIER]`: a renderer's `deflection` against a versioned,
checksummed ray set committed with the suite (benchmarks/conformance/rays-v1.csv and its
manifest rays-v1.json): rays across every regime (`benchmarks._rayset`), each with its exact
answer (the mpmath formulation at 40 digits, so exact to float64) and the elliptic reference's
certified error bound (`reference.uncertainty`). Per regime: the fate confusion, statistics of
the landing-angle error (|dphi - dphi_ref| folded into [0, pi]: where the landing points lie
apart), and the tier met: a regime meets a tier when no status differs and every ray's error is
within the tier's tolerance plus the reference's own bound on that ray (so a float64 renderer
as good as the reference meets "reference", even on rays 1e-12 from the shadow's edge, whose
answer moves by 1e-4 when alpha moves by one ulp). Exit 1 when a regime the renderer takes
misses the required tier, or a call fails. `--write-set` (maintainers) regenerates the set.
conformance.json, conformance.csv."""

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
from scene import Status

from . import _metrics as metrics
from . import _rayset, renderers

SET_DIR = os.path.join(os.path.dirname(__file__), "conformance")  # package data
SET_NAME = "rays-v1"
SEED, FRACTION = 18, 0.2  # the set's generator: ~2,000 rays over 234 groups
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


def _f(v) -> str:
    return "" if v is None else repr(float(v))


def write_set(folder=SET_DIR) -> dict:
    """Regenerate the ray set (deterministic: seed SEED, FRACTION of the certification's
    groups): CSV rows in COLUMNS, then the manifest with the CSV's sha256."""
    rng = np.random.default_rng(SEED)
    groups = _rayset.rays(rng, 0, fraction=FRACTION)
    rows, rid = [], 0
    for kind in ("canonic", "rain", "fall"):
        mine = [g for g in groups if g[1] == kind]
        alpha = np.concatenate([g[5] for g in mine])
        r = np.concatenate([np.full(len(g[5]), g[3]) for g in mine])
        rs = np.concatenate([np.full(len(g[5]), g[4]) for g in mine])
        rst = np.concatenate([np.full(len(g[5]), g[2]) for g in mine]) if kind == "fall" else None
        kw = {"observer": kind, "r_start": rst}
        st, dp = reference.deflection(alpha, r, rs, formulation="mpmath", digits=40, **kw)
        bound = reference.uncertainty(alpha, r, rs, **kw)
        regime = np.concatenate([[g[0]] * len(g[5]) for g in mine])
        for j in range(alpha.size):
            on = int(st[j]) == Status.SPHERE
            rows.append(
                (rid, regime[j], kind, _f(None if rst is None else rst[j]), _f(r[j]),
                 _f(rs[j]), _f(alpha[j]), int(st[j]), _f(dp[j] if on else 0.0),
                 _f(bound[j] if on else 0.0))
            )  # fmt: skip
            rid += 1
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    w.writerows(rows)
    text = buf.getvalue()
    diskio.write_text(os.path.join(folder, f"{SET_NAME}.csv"), text)
    counts = {}
    for row in rows:
        counts[row[1]] = counts.get(row[1], 0) + 1
    fates = {s.name: sum(1 for row in rows if row[7] == int(s)) for s in Status}
    manifest = {
        "name": SET_NAME,
        "version": 1,
        "file": f"{SET_NAME}.csv",
        "sha256": hashlib.sha256(text.encode()).hexdigest(),
        "rays": len(rows),
        "regimes": counts,
        "fates": fates,
        "generator": {"module": "benchmarks._rayset.rays", "seed": SEED, "fraction": FRACTION},
        "truth": "reference.deflection(formulation='mpmath', digits=40): exact to float64",
        "uncertainty": "reference.uncertainty: the elliptic reference's certified bound (rad)",
        "units": "G = c = 1, R = 1; alpha rad (viewing direction to the direction of the "
        "centre, rest space), dphi rad (windings included), r_sphere inf = infinity",
        "provenance": diskio.provenance(),
    }
    diskio.write_json(os.path.join(folder, f"{SET_NAME}.json"), manifest)
    return manifest


def load_set(folder=SET_DIR) -> tuple:
    """(manifest, columns as numpy arrays), the CSV checked against the manifest's sha256."""
    try:
        with open(os.path.join(folder, f"{SET_NAME}.json")) as f:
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
            "regenerate it with `conformance --write-set`."
        )
    rows = list(csv.DictReader(io.StringIO(raw.decode())))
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
    d = np.abs(np.asarray(dphi, np.float64) - ref) % (2 * math.pi)
    return np.minimum(d, 2 * math.pi - d)


def _groups(cols, regime):
    """The calls of one regime: rays of one observer kind and one sky sphere, on one side of
    the horizon and of the sphere, share a call (a renderer declines what it cannot take per
    call, by raising ValueError, and keeps the rest of the regime)."""
    m = cols["regime"] == regime
    side = {"kind": cols["observer"], "rs": cols["r_sphere"], "out": cols["r_obs"] > 1.0,
            "below": cols["r_obs"] < cols["r_sphere"]}  # fmt: skip
    keys = sorted({
        (k, float(rs), bool(o), bool(b))
        for k, rs, o, b in zip(side["kind"][m], side["rs"][m], side["out"][m], side["below"][m],
                               strict=True)
    }, key=repr)  # fmt: skip
    for kind, rs, outside, below in keys:
        sel = m & (side["kind"] == kind) & (side["rs"] == rs)
        sel &= (side["out"] == outside) & (side["below"] == below)
        label = (
            f"{kind}, r_sphere {rs:g} {'outside' if below else 'inside'} the observer, "
            f"{'outside' if outside else 'inside'} the horizon"
        )
        yield kind, label, sel


def score(rend, cols) -> dict:
    """Per regime: rays, the calls declined (with the reason) or failed, the confusion, error
    statistics, the tier met (`_groups`: one deflection call per kind, sphere and side)."""
    out = {}
    n_codes = len(Status)
    for regime in dict.fromkeys(cols["regime"].tolist()):
        res = {"rays": 0, "declined": {}, "errors": []}
        cm = np.zeros((n_codes,) * 2, int)
        errs, allow, taken = [], [], 0
        for kind, label, m in _groups(cols, regime):
            n = int(m.sum())
            res["rays"] += n
            kw = {"observer": kind, "R": 1.0}
            kw["r_start"] = cols["r_start"][m] if kind == "fall" else None
            try:
                st, dp = rend.deflection(cols["alpha"][m], cols["r_obs"][m], cols["r_sphere"][m],
                                         **kw)  # fmt: skip
                st, dp = np.asarray(st), np.asarray(dp, np.float64)
                if st.shape != (n,) or dp.shape != (n,):
                    raise renderers.RendererError(
                        f"deflection returned shapes {st.shape}, {dp.shape} for {n} rays"
                    )
                if not np.all(np.isin(st, [int(s) for s in Status])):
                    bad = sorted(set(st.tolist()) - {int(s) for s in Status})
                    raise renderers.RendererError(f"unknown status codes {bad}")
            except ValueError as e:
                res["declined"][label] = str(e)
                continue
            except Exception as e:
                res["errors"].append(f"{label}: {type(e).__name__}: {e}")
                continue
            taken += n
            ref_st = cols["status"][m]
            cm += metrics.confusion(ref_st, st)
            both = (ref_st == Status.SPHERE) & (st == Status.SPHERE)
            e = landing_error(dp[both], cols["dphi"][m][both])
            e = np.where(np.isfinite(e), e, math.pi)  # a NaN angle is the worst error
            errs.append(e)
            allow.append(cols["uncertainty_rad"][m][both])
        e = np.concatenate(errs) if errs else np.zeros(0)
        a = np.concatenate(allow) if allow else np.zeros(0)
        mism = int(cm.sum() - np.trace(cm))
        tier = None
        if taken and not res["errors"] and mism == 0:
            for name, tol in sorted(TIERS.items(), key=lambda kv: kv[1]):  # tightest first
                if np.all(e <= tol + a):
                    tier = name
                    break
        out[regime] = {
            **res,
            "rays_taken": taken,
            "status_mismatches": mism,
            "confusion": cm.tolist(),
            "error_rad": metrics.stats(e),
            "tier": tier,
        }
    return out


def run(args) -> int:
    if args.write_set:
        m = write_set()
        print(f"wrote {m['rays']} rays to {SET_DIR}/{m['file']} (sha256 {m['sha256'][:16]}...)")
        return 0
    if args.require is not None and args.require not in TIERS:
        raise ValueError(f"--require must be one of {list(TIERS)}, got {args.require!r}.")
    names = list(args.config or []) + list(args.renderer or [])
    if not names:
        raise ValueError("conformance needs --renderer M:O (or --config NAME).")
    rends = renderers.resolve(names, args.set)
    manifest, cols = load_set()
    doc = {"provenance": diskio.provenance(), "set": manifest, "tiers": TIERS, "renderers": {}}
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
                "declined": "; ".join(f"{k}: {v}" for k, v in r["declined"].items()) or None,
                "errors": "; ".join(r["errors"]) or None,
                "status_mismatches": r["status_mismatches"],
                "err_median_rad": st["median"], "err_p99_rad": st["p99"], "err_max_rad": st["max"],
                "tier": r["tier"],
            })  # fmt: skip
            if r["errors"]:
                failed.append(f"{name} {regime}: {r['errors'][0]}")
            elif args.require and r["rays_taken"]:
                ok = r["tier"] is not None and order.index(r["tier"]) >= order.index(args.require)
                if not ok:
                    failed.append(f"{name} {regime}: tier {r['tier']} < required {args.require}")
    diskio.write_json(os.path.join(args.out, "conformance.json"), doc)
    diskio.write_csv(os.path.join(args.out, "conformance.csv"), rows)
    from ._compare import fmt

    print(
        f"conformance set {manifest['name']} ({manifest['rays']} rays, sha256 "
        f"{manifest['sha256'][:12]}...)"
    )
    for r in rows:
        what = (
            f"not supported, {r['declined']}" if not r["rays_taken"] else
            f"ERROR {r['errors']}" if r["errors"] else
            f"mismatches {r['status_mismatches']:3d}  median {fmt(r['err_median_rad'])}  "
            f"p99 {fmt(r['err_p99_rad'])}  max {fmt(r['err_max_rad'])}  tier {r['tier'] or '-'}"
            + (f"  (declined: {r['declined']})" if r["declined"] else "")
        )  # fmt: skip
        print(f"{r['renderer']:14s} {r['regime']:14s} {r['rays']:5d} rays  {what}")
    for f in failed:
        print(f"NONCONFORMING {f}", file=sys.stderr)
    print(f"wrote {args.out}/conformance.json, conformance.csv")
    return 1 if failed else 0
