"""`conformance --rays disk-v1 --renderer M:O [--require TIER]` (issue 34, part 3): a
renderer's per-ray disk intersection, `radius_at(alpha, phi, r_obs, r_sphere, *, observer,
r_start, R)`, against a versioned, checksummed set of disk crossings committed with the suite
(benchmarks/conformance/disk-v1.csv and its manifest disk-v1.json).

The rows are `benchmarks._rayset.crossings`: rays-v2's rays of every regime, each at phi =
phi_0 + k pi for k = 0, 1, 2 (the crossings of a plane through the observer at a random
inclination: the direct image, the lensing ring and the photon ring), kept where a disk can lie
(the exact radius within [R_MIN, R_MAX]) and at the first crossing past the ray's end (the
end within pi before phi: where a renderer could claim a crossing the ray does not make).
Each row holds the exact radius r_k (mpmath at 40 digits: exact to float64; empty where the
ray has ended), the ray's end angle (the orbital angle it sweeps to its end,
`reference.end_angle`) and the elliptic reference's certified bound on its own radius
(`reference.radius_uncertainty`; inf where the ray's fate, or whether phi lies before its
end, is not certain).

Per regime and order k: the rows; the end mismatches (one says the ray has ended before phi,
the other gives a radius) on rows the reference certifies; statistics of |dr| / r over the
rows both give a radius; and the tier met. A row (regime, k) meets a tier of tolerance tol
when every certain row with a radius in both has |dr| / r <= tol + bound / r, and no end
mismatch lies farther than tol (rad) from the ray's end angle (a table carries each ray's end
angle to its own accuracy: the same angle tolerances as the deflection tiers); a (regime, k)
with no radius in both to score gets no tier (and is not held to --require). Rows the
reference cannot certify (bound inf) are counted apart ("uncertain") and excused. Calls are
grouped as the deflection sets' (`_conformance._groups`); a renderer declines a call by raising
`benchmarks.renderers.Declined`. G = c = 1, R = 1."""

import math
import os
import sys

import numpy as np

import diskio
import reference
import scene as sc

from .. import _rayset, renderers
from ..harness import _metrics as metrics
from ..harness._output import write_results
from . import _conformance as conf

# name -> (version, generator); each set is generator(np.random.default_rng(SEED), 0,
# fraction=FRACTION), cut to the disk's radii
DISK_SETS = {"disk-v1": (1, _rayset.crossings)}
assert tuple(DISK_SETS) == conf.DISK_SET_NAMES  # (the names the CLI dispatches on)
SEED, FRACTION = 34, 0.5  # ~7,000 rays of rays-v2's 315 groups, three crossings each
R_MIN, R_MAX = 1.5, 1000.0  # the radii where a disk can lie (R): the photon sphere to far out
TIERS = conf.TIERS  # the same names and numbers: relative radius error, and end angle (rad)
COLUMNS = (
    "id", "regime", "observer", "r_start", "r_obs", "r_sphere", "alpha", "k", "phi",
    "radius", "end_angle_rad", "radius_uncertainty",
)  # fmt: skip


def _f(v) -> str:
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else repr(float(v))


def _by_kind(cols, fn, out):
    """out[m] = fn(m, kind, r_start) for the rows m of each observer kind (r_start None for
    a kind without one): the per-ray APIs take one kind per call."""
    for kind in dict.fromkeys(cols["kind"].tolist()):
        m = cols["kind"] == kind
        out[m] = fn(m, kind, cols["r_start"][m] if sc.radial_kind(kind).needs_r_start else None)
    return out


def _exact(cols):
    """(radius, end angle) of every row from mpmath (`reference.radius_at`'s mpmath
    formulation, `reference.end_angle`), one end angle per ray."""

    def radius(m, kind, rst):
        return reference.radius_at(cols["alpha"][m], cols["phi"][m], cols["r_obs"][m],
                                   cols["r_sphere"][m], observer=kind, r_start=rst,
                                   formulation="mpmath", digits=40)  # fmt: skip

    def end(m, kind, rst):
        rays = np.stack([cols["alpha"][m], cols["r_obs"][m], cols["r_sphere"][m],
                         np.zeros(int(m.sum())) if rst is None else rst], 1)  # fmt: skip
        uniq, inv = np.unique(rays, axis=0, return_inverse=True)
        e = reference.end_angle(uniq[:, 0], uniq[:, 1], uniq[:, 2], observer=kind,
                                r_start=None if rst is None else uniq[:, 3], digits=40)  # fmt: skip
        return e[inv.ravel()]

    n = cols["alpha"].size
    return _by_kind(cols, radius, np.empty(n)), _by_kind(cols, end, np.empty(n))


def _bounds(cols):
    def bound(m, kind, rst):
        return reference.radius_uncertainty(
            cols["alpha"][m],
            cols["phi"][m],
            cols["r_obs"][m],
            cols["r_sphere"][m],
            observer=kind,
            r_start=rst,
        )

    return _by_kind(cols, bound, np.empty(cols["alpha"].size))


def write_set(folder=conf.SET_DIR, name="disk-v1") -> dict:
    """Regenerate a disk crossing set (deterministic: seed SEED, FRACTION of rays-v2's
    groups): CSV rows in COLUMNS, then the manifest with the CSV's sha256. Slow (mpmath on
    every row: minutes)."""
    if name not in DISK_SETS:
        raise ValueError(f"unknown disk conformance set {name!r}; known: {sorted(DISK_SETS)}.")
    version, generator = DISK_SETS[name]
    cols = generator(np.random.default_rng(SEED), 0, fraction=FRACTION)
    radius, end = _exact(cols)
    # where a disk can lie, and the first crossing past each ray's end (the end within the
    # last pi before phi: the one a renderer could claim wrongly; the later ones are as ended)
    ended = np.isnan(radius) & (end > cols["phi"] - math.pi)
    keep = ended | ((radius >= R_MIN) & (radius <= R_MAX))
    cols = {k: v[keep] for k, v in cols.items()}
    radius, end = radius[keep], end[keep]
    bound = _bounds(cols)
    rows = []
    for j in range(radius.size):
        rows.append(
            (j, cols["regime"][j], cols["kind"][j], _f(cols["r_start"][j]), _f(cols["r_obs"][j]),
             _f(cols["r_sphere"][j]), _f(cols["alpha"][j]), int(cols["k"][j]),
             _f(cols["phi"][j]), _f(radius[j]), _f(end[j]), _f(bound[j]))
        )  # fmt: skip
    digest = conf.write_rows(folder, name, COLUMNS, rows)
    regimes, orders = {}, {}
    for row in rows:
        regimes[row[1]] = regimes.get(row[1], 0) + 1
        orders[str(row[7])] = orders.get(str(row[7]), 0) + 1
    manifest = {
        "name": name,
        "kind": "disk crossings",
        "version": version,
        "file": f"{name}.csv",
        "sha256": digest,
        "rows": len(rows),
        "rays": len({(r[2], r[3], r[4], r[5], r[6]) for r in rows}),
        "regimes": regimes,
        "orders": orders,
        "ended_rows": int(np.isnan(radius).sum()),
        "uncertain_rows": int(np.isinf(bound).sum()),
        "generator": {
            "module": f"benchmarks._rayset.{generator.__name__}",
            "seed": SEED,
            "fraction": FRACTION,
            "radii": [R_MIN, R_MAX],
        },
        "truth": "reference.radius_at(formulation='mpmath', digits=40): exact to float64; "
        "empty where the ray has ended before phi",
        "end_angle": "reference.end_angle(digits=40): the orbital angle the ray sweeps to its "
        "end (rad), mpmath",
        "uncertainty": "reference.radius_uncertainty: the elliptic reference's certified bound "
        "on its radius (R); inf where the fate, or whether phi lies before the end, is not "
        "certain",
        "units": "G = c = 1, R = 1; alpha rad (viewing direction to the direction of the "
        "centre, rest space), phi rad (the orbital angle swept from the observer), radius R, "
        "r_sphere inf = infinity",
        "provenance": diskio.provenance(),
    }
    diskio.write_json(os.path.join(folder, f"{name}.json"), manifest)
    return manifest


def load_set(folder=conf.SET_DIR, name="disk-v1") -> tuple:
    """(manifest, columns as numpy arrays) of the disk set `name`, the CSV checked against the
    manifest's sha256 (radius and radius_uncertainty NaN where the ray has ended)."""
    if name not in DISK_SETS:
        raise ValueError(f"unknown disk conformance set {name!r}; known: {sorted(DISK_SETS)}.")
    manifest, rows = conf.read_checked(folder, name, f"conformance --rays {name} --write-set")
    num = ("r_obs", "r_sphere", "alpha", "phi", "end_angle_rad")
    cols = {k: np.array([float(r[k]) for r in rows]) for k in num}
    for k in ("r_start", "radius", "radius_uncertainty"):  # empty: NaN
        cols[k] = np.array([float(r[k]) if r[k] else np.nan for r in rows])
    cols["k"] = np.array([int(r["k"]) for r in rows], np.int64)
    for k in ("regime", "observer"):
        cols[k] = np.array([r[k] for r in rows])
    return manifest, cols


def _call(rend, cols, kind, m):
    """One radius_at call on the rows m: radii (N,) float64, checked for shape."""
    n = int(m.sum())
    rst = cols["r_start"][m] if sc.radial_kind(kind).needs_r_start else None
    got = rend.radius_at(cols["alpha"][m], cols["phi"][m], cols["r_obs"][m], cols["r_sphere"][m],
                         observer=kind, r_start=rst, R=1.0)  # fmt: skip
    got = np.asarray(got, np.float64)
    if got.shape != (n,):
        raise renderers.RendererError(f"radius_at returned shape {got.shape} for {n} rows")
    return got


def _tier(rel, allow, margins):
    """The tightest tier whose tolerance covers every error (plus the reference's bound) and
    every end mismatch's distance from the end angle; None when none does."""
    for name, tol in sorted(TIERS.items(), key=lambda kv: kv[1]):
        if np.all(rel <= tol + allow) and np.all(margins <= tol):
            return name
    return None


def score(rend, cols) -> dict:
    """Per "regime/k=K": rows; the calls declined, grouped by reason, and the rows they held;
    the calls that failed; the end mismatches on certain rows (and their largest distance from
    the ray's end angle, rad); the uncertain rows and their mismatches; |dr| / r statistics
    over the certain rows with a radius in both (`rows_scored` of them); the tier met (None
    where no row was scored)."""
    acc = {}
    for regime in dict.fromkeys(cols["regime"].tolist()):
        for kind, label, m in conf._groups(cols, regime):
            try:
                got = _call(rend, cols, kind, m)
                failure = None
            except renderers.Declined as e:
                got, failure = None, ("declined", str(e) or "declined (no reason given)")
            except Exception as e:
                got, failure = None, ("error", f"{label}: {renderers.decline_hint(e)}")
            for k in sorted(set(cols["k"][m].tolist())):
                a = acc.setdefault(f"{regime}/k={k}", {
                    "rows": 0, "declined": {}, "rows_declined": 0, "errors": [], "rows_taken": 0,
                    "end_mismatches": 0, "uncertain_rows": 0, "uncertain_mismatches": 0,
                    "_rel": [], "_allow": [], "_margin": []})  # fmt: skip
                mk = cols["k"][m] == k
                n = int(mk.sum())
                a["rows"] += n
                if failure and failure[0] == "declined":
                    a["declined"].setdefault(failure[1], []).append(label)
                    a["rows_declined"] += n
                    continue
                if failure:
                    if failure[1] not in a["errors"]:
                        a["errors"].append(failure[1])
                    continue
                a["rows_taken"] += n
                ref = cols["radius"][m][mk]
                bound = cols["radius_uncertainty"][m][mk]
                g = got[mk]
                uncertain = np.isinf(bound)
                differ = np.isfinite(ref) != np.isfinite(g)
                a["end_mismatches"] += int(np.sum(differ & ~uncertain))
                a["uncertain_rows"] += int(uncertain.sum())
                a["uncertain_mismatches"] += int(np.sum(differ & uncertain))
                margin = np.abs(cols["end_angle_rad"][m][mk] - cols["phi"][m][mk])
                a["_margin"].append(margin[differ & ~uncertain])
                both = np.isfinite(ref) & np.isfinite(g) & ~uncertain
                a["_rel"].append(np.abs(g[both] / ref[both] - 1.0))
                a["_allow"].append(bound[both] / ref[both])
    out = {}
    for key, a in acc.items():
        cat = lambda v: np.concatenate(v) if v else np.zeros(0)  # noqa: E731
        rel, allow, margins = cat(a.pop("_rel")), cat(a.pop("_allow")), cat(a.pop("_margin"))
        # a tier needs a radius to judge: a (regime, k) whose rows all ended (or are
        # uncertain) is counted, its end mismatches reported, and given no tier
        ok = a["rows_taken"] and not a["errors"] and rel.size
        out[key] = dict(
            a,
            rows_scored=int(rel.size),
            end_mismatch_max_margin_rad=float(margins.max()) if margins.size else None,
            rel_error=metrics.stats(rel),
            tier=_tier(rel, allow, margins) if ok else None,
        )
    return out


def _line(r, fmt) -> str:
    """One printed line of a (regime, k) (the reasons and errors in full are in the JSON/CSV)."""
    if (untaken := conf.untaken_line(r, "rows_taken")) is not None:
        return untaken
    st = r["rel_error"]
    what = (
        f"end mismatches {r['end_mismatches']:3d}  |dr|/r median {fmt(st['median'])}  "
        f"p99 {fmt(st['p99'])}  max {fmt(st['max'])}  tier {r['tier'] or '-'}"
    )
    if not r["rows_scored"]:
        what += "  (no radius in both to score: no tier)"
    if r["uncertain_rows"]:
        what += f"  (uncertain: {r['uncertain_rows']}, {r['uncertain_mismatches']} differ)"
    if r["rows_declined"]:
        what += f"  (declined {r['rows_declined']} rows)"
    if r["errors"]:
        what += f"  ERROR in {len(r['errors'])} call(s): {conf._short(r['errors'][0])}"
    return what


def run(args, set_name) -> int:
    if args.write_set:
        m = write_set(name=set_name)
        print(f"wrote {m['rows']} rows to {conf.SET_DIR}/{m['file']} (sha256 "
              f"{m['sha256'][:16]}...)")  # fmt: skip
        return 0
    rends = conf.renderers_for(args)  # (the tiers are the deflection sets': TIERS)
    manifest, cols = load_set(name=set_name)
    doc = {"set": manifest, "tiers": TIERS, "renderers": {}}
    failed, rows = [], []
    order = list(TIERS)  # loosest first
    for name, rend in rends.items():
        if not callable(getattr(rend, "radius_at", None)):
            print(f"{name}: not supported, the renderer has no radius_at(...)")
            doc["renderers"][name] = {"identity": renderers.identity(rend),
                                      "declined": "no radius_at"}  # fmt: skip
            continue
        per = score(rend, cols)
        doc["renderers"][name] = {"identity": renderers.identity(rend), "orders": per}
        for key, r in per.items():
            regime, k = key.rsplit("/k=", 1)
            st = r["rel_error"]
            rows.append({
                "renderer": name, "renderer_version": rend.version, "regime": regime,
                "k": int(k), "rows": r["rows"], "rows_taken": r["rows_taken"],
                "rows_declined": r["rows_declined"], "rows_scored": r["rows_scored"],
                "declined_calls": sum(len(v) for v in r["declined"].values()),
                "declined": conf.declined_text(r["declined"]),
                "errors": "; ".join(r["errors"]) or None,
                "end_mismatches": r["end_mismatches"],
                "end_mismatch_max_margin_rad": r["end_mismatch_max_margin_rad"],
                "uncertain_rows": r["uncertain_rows"],
                "uncertain_mismatches": r["uncertain_mismatches"],
                "rel_err_median": st["median"], "rel_err_p99": st["p99"],
                "rel_err_max": st["max"], "tier": r["tier"],
            })  # fmt: skip
            if r["errors"]:
                failed.append(f"{name} {key}: {r['errors'][0]}")
            elif args.require and r["rows_scored"]:
                if r["tier"] is None or order.index(r["tier"]) < order.index(args.require):
                    failed.append(f"{name} {key}: tier {r['tier'] or '- (none met)'} < required "
                                  f"{args.require}")  # fmt: skip
    write_results(args.out, "conformance", doc, rows, say=False)
    from ..harness._compare import fmt

    print(f"conformance set {manifest['name']} ({manifest['rows']} disk crossings of "
          f"{manifest['rays']} rays, sha256 {manifest['sha256'][:12]}...)")  # fmt: skip
    for name in rends:
        per = doc["renderers"][name].get("orders", {})
        for key, r in per.items():
            print(f"{name:14s} {key:22s} {r['rows']:5d} rows  {_line(r, fmt)}")
    for f in failed:
        print(f"NONCONFORMING {f}", file=sys.stderr)
    print(f"wrote {args.out}/conformance.json, conformance.csv (every reason and error in full)")
    return 1 if failed else 0
