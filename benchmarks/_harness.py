"""Shared machinery of the harness commands: a result store that makes every finished unit of
work durable (atomic JSON per unit; a rerun resumes), a reference cache, fast-path renders
that record a refusal instead of failing, and CSV output."""

import csv
import dataclasses
import hashlib
import io
import json
import os
import tempfile

import numpy as np

import fastpath
import reference
import scene as sc
from scene import RenderResult

from . import _metrics as metrics

FORMAT_VERSION = 2  # of every JSON the harness writes; bumped when fields change meaning


def _atomic_bytes(path, data: bytes):
    d = os.path.dirname(os.path.abspath(path))
    os.makedirs(d, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp.", dir=d)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_json(path, obj):
    """Atomic JSON (temporary file in the same folder, then rename)."""
    # allow_nan=False: strict JSON only (a NaN or inf is a bug to surface, not to write)
    text = json.dumps(obj, indent=2, sort_keys=True, default=_jsonable, allow_nan=False) + "\n"
    _atomic_bytes(path, text.encode())


def _jsonable(x):
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating):
        return float(x)
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def write_csv(path, rows: list):
    """Atomic CSV of dict rows; the columns are the union of the rows' keys, in first-seen
    order."""
    cols = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: _cell(v) for k, v in r.items()})
    _atomic_bytes(path, buf.getvalue().encode())


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return v


def key_id(key: dict) -> str:
    return hashlib.sha256(json.dumps(key, sort_keys=True, default=repr).encode()).hexdigest()[:20]


class Store:
    """Per-unit results under <out>/results/<label>.<id>.json, each written atomically; a
    unit whose stored key matches is reused (resume), unless fresh=True."""

    def __init__(self, out: str, fresh: bool = False):
        self.dir = os.path.join(out, "results")
        self.fresh = fresh
        self.reused = 0
        self.computed = 0

    def path(self, label, key):
        safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in label)
        return os.path.join(self.dir, f"{safe}.{key_id(key)}.json")

    def get(self, label, key):
        p = self.path(label, key)
        if self.fresh or not os.path.isfile(p):
            return None
        try:
            with open(p) as f:
                obj = json.load(f)
        except (OSError, json.JSONDecodeError):
            return None  # a damaged unit is recomputed (atomic writes make this rare)
        if obj.get("format_version") != FORMAT_VERSION:
            return None  # written by another version of the harness: recompute
        if obj.get("key") != json.loads(json.dumps(key, default=repr)):
            return None
        self.reused += 1
        return obj

    def put(self, label, key, obj):
        obj = dict(obj, key=key, format_version=FORMAT_VERSION)
        write_json(self.path(label, key), obj)
        self.computed += 1
        return obj


def config_dict(cfg) -> dict:
    return dataclasses.asdict(cfg)


_ref_mem: dict = {}


def reference_result(s: sc.Scene, scene_hash: str, cfg=None, cache_dir=None) -> RenderResult:
    """The reference render of a frame, cached in memory and (when cache_dir is given) as an
    .npz keyed by the scene hash and the reference configuration, so that compare, sweep,
    horizon and regress share it and a rerun does not redo it."""
    cfg = cfg or reference.ReferenceConfig()
    key = key_id({"scene": scene_hash, "reference": config_dict(cfg)})
    if key in _ref_mem:
        return _ref_mem[key]
    path = os.path.join(cache_dir, f"{key}.npz") if cache_dir else None
    if path and os.path.isfile(path):
        try:
            with np.load(path) as z:
                res = RenderResult(**{k: z[k] for k in z.files})
            _ref_mem[key] = res
            return res
        except (OSError, ValueError, KeyError):
            pass  # damaged cache entry: recompute
    res = reference.render(s, cfg)
    res = RenderResult(**{k: np.asarray(v) for k, v in _fields(res).items()})
    if path:
        buf = io.BytesIO()
        np.savez_compressed(buf, **_fields(res))
        _atomic_bytes(path, buf.getvalue())
    _ref_mem[key] = res
    return res


def _fields(res):
    return {f.name: getattr(res, f.name) for f in dataclasses.fields(res)}


def fast_result(s: sc.Scene, cfg, table=None):
    """(RenderResult, None) or (None, reason) when the configuration refuses the scene (the
    thesis's pipeline is undefined at r = R exactly)."""
    try:
        res = fastpath.render(s, cfg, table=table)
    except ValueError as e:
        return None, str(e)
    return RenderResult(**{k: np.asarray(v) for k, v in _fields(res).items()}), None


def flat_row(prefix: dict, summary: dict) -> dict:
    """One CSV row from a comparison summary: error statistics per band, CIEDE2000, counts."""
    row = dict(prefix)
    if summary is None:
        return row
    row["pixels"] = summary["pixels"]
    row["misclassified"] = summary["misclassified"]
    row["reference_ill_conditioned"] = summary["reference_ill_conditioned"]
    for band, st in summary["error_rad"].items():
        for k in ("count", *metrics.QUANTILES, "max"):
            row[f"err_{band}_{k}"] = st[k]
    for k in ("median", "p99", "max", "mean"):
        row[f"dE2000_{k}"] = summary["delta_e_2000"][k]
    for n, v in summary["status_counts_reference"].items():
        row[f"ref_{n}"] = v
    for n, v in summary["status_counts_fast"].items():
        row[f"fast_{n}"] = v
    return row
