"""Shared machinery of the harness commands (one module each, listed in
`benchmarks.commands.COMMANDS`): a result store that makes every finished unit of work
durable (atomic JSON per unit; a rerun resumes), a reference cache, fast-path renders that
record a refusal instead of failing, the catalogue frames a command runs over, the
configurations it runs (with --set overrides), and the one (frame, configuration) comparison
that compare, horizon and regress share."""

import dataclasses
import functools
import hashlib
import io
import json
import math
import os
import sys

import numpy as np

import diskio
import fastpath
import reference
import scene as sc
from scene import RenderResult

from .. import renderers
from . import _catalogue as cat
from . import _metrics as metrics
from . import _truth
from ._disk_metrics import disk_compare, flat_columns, order_images

FORMAT_VERSION = 2  # of every JSON the harness writes; bumped when fields change meaning
DEFAULT_CONFIGS = ("thesis", "sigma")


def key_id(key: dict) -> str:
    return hashlib.sha256(json.dumps(key, sort_keys=True, default=repr).encode()).hexdigest()[:20]


# the packages whose code computes a stored result: a change to any of their sources makes the
# results and reference renders stored under --out stale (a version string would not: the
# built-ins carry the suite's version, which does not move with every commit)
REFERENCE_CODE = ("scene", "analytic", "reference")
HARNESS_CODE = (*REFERENCE_CODE, "fastpath", "benchmarks", "diskio")
_SUITE_ROOT = os.path.dirname(cat.BENCHMARKS_DIR)


@functools.cache
def code_fingerprint(packages: tuple = HARNESS_CODE) -> str:
    """sha256 (20 hex digits) of the .py sources of these packages of the suite, as installed
    or checked out: part of every stored unit's key and of the reference cache's."""
    h = hashlib.sha256()
    for pkg in packages:
        root = os.path.join(_SUITE_ROOT, pkg)
        for d, subdirs, files in os.walk(root):
            subdirs[:] = sorted(x for x in subdirs if x != "__pycache__")
            for f in sorted(x for x in files if x.endswith(".py")):
                path = os.path.join(d, f)
                h.update(os.path.relpath(path, _SUITE_ROOT).encode() + b"\0")
                with open(path, "rb") as fh:
                    h.update(fh.read() + b"\0")
    return h.hexdigest()[:20]


def _source_digest(path: str) -> str | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return _digest_of(path, st.st_mtime_ns, st.st_size)


@functools.cache
def _digest_of(path, mtime_ns, size):  # read once per version of the file
    try:
        with open(path, "rb") as f:
            return hashlib.sha256(f.read()).hexdigest()[:20]
    except OSError:
        return None


def renderer_code(renderer) -> str | None:
    """sha256 of the source file that defines a renderer's class (a plugin's module; the
    built-ins' is the suite's own, already in `code_fingerprint`), or None where there is no
    readable file (a class made at run time): stored with its results, so that a renderer
    edited without a version bump is not scored from an earlier run's units."""
    mod = sys.modules.get(type(renderer).__module__)
    path = getattr(mod, "__file__", None)
    return _source_digest(os.path.abspath(path)) if path else None


def unit_identity(renderer) -> dict:
    """A renderer's identity as it enters a stored unit's key: `renderers.identity` and the
    digest of its source file (`renderer_code`)."""
    return dict(renderers.identity(renderer), source=renderer_code(renderer))


class Store:
    """Per-unit results under <out>/results/<label>.<id>.json, each written atomically; a
    unit whose stored key matches is reused (resume), unless fresh=True."""

    def __init__(self, out: str, fresh: bool = False):
        self.dir = os.path.join(out, "results")
        self.fresh = fresh
        self.reused = 0
        self.computed = 0

    @staticmethod
    def _keyed(key):
        return dict(key, code=code_fingerprint())  # the harness's code, so stale units miss

    def path(self, label, key):
        safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in label)
        return os.path.join(self.dir, f"{safe}.{key_id(self._keyed(key))}.json")

    def get(self, label, key):
        p = self.path(label, key)
        key = self._keyed(key)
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
        obj = dict(obj, key=self._keyed(key), format_version=FORMAT_VERSION)
        diskio.write_json(self.path(label, key), obj)
        self.computed += 1
        return obj


def fast_config(name, flag="--config"):
    """The built-in fast-path configuration a command that calls the fast path itself (not
    through the renderer interface) was given, or ValueError naming the flag, the value and
    the known names (before any work)."""
    try:
        return fastpath.resolve(name)  # the one resolver of configuration names
    except ValueError as e:
        raise ValueError(f"{flag}: {e}") from None


def config_dict(cfg) -> dict:
    """A configuration's fields as recorded (a FastConfig's with its family as `table`)."""
    return cfg.settings() if callable(getattr(cfg, "settings", None)) else dataclasses.asdict(cfg)


_ref_mem: dict = {}


def reference_result(
    s: sc.Scene, scene_hash: str, cfg=None, cache_dir=None, uncertainty=True
) -> RenderResult:
    """The reference render of a frame with its per-pixel uncertainty bound (elliptic), cached
    in memory and (when cache_dir is given) as an .npz keyed by the scene hash, the
    reference configuration and the reference's code (`code_fingerprint(REFERENCE_CODE)`), so
    that compare, sweep, horizon and regress share it, a rerun does not redo it, and a render
    made by earlier reference code is never reused."""
    cfg = cfg or reference.ReferenceConfig()
    bound = uncertainty and not cfg.integrates  # the bound is the elliptic formulation's
    key = key_id({"scene": scene_hash, "reference": config_dict(cfg), "uncertainty": bound,
                  "code": code_fingerprint(REFERENCE_CODE)})  # fmt: skip
    path = os.path.join(cache_dir, f"{key}.npz") if cache_dir else None
    if key in _ref_mem:  # an earlier run in this process: still kept under this cache_dir
        if path and not os.path.isfile(path):
            _write_npz(path, _ref_mem[key])
        return _ref_mem[key]
    if path and os.path.isfile(path):
        try:
            with np.load(path) as z:
                res = RenderResult(**{k: z[k] for k in z.files})
            _ref_mem[key] = res
            return res
        except (OSError, ValueError, KeyError):
            pass  # damaged cache entry: recompute
    res = reference.render(s, cfg, uncertainty=bound)
    res = RenderResult(**{k: np.asarray(v) for k, v in _fields(res).items()})
    if path:
        _write_npz(path, res)
    _ref_mem[key] = res
    return res


def _write_npz(path, res):
    buf = io.BytesIO()
    np.savez_compressed(buf, **_fields(res))
    diskio.write_bytes(path, buf.getvalue())


def _fields(res):
    """The result's arrays by name (fields that were not computed, None, left out)."""
    fields = ((f.name, getattr(res, f.name)) for f in dataclasses.fields(res))
    return {k: v for k, v in fields if v is not None}


def fast_result(s: sc.Scene, cfg, table=None):
    """(RenderResult, None) or (None, reason) when the configuration refuses the scene
    (`fastpath.supports`: the thesis's pipeline is undefined at r = R exactly, float16 has
    limits)."""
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
        row[f"dE2000_{k}"] = (summary.get("delta_e_2000") or {}).get(k)
    for band, st in (summary.get("g_rel") or {}).items():
        for k in ("median", "p99", "max"):
            row[f"g_rel_{band}_{k}"] = st[k]
    mu = summary.get("mu_rel") or {}
    for band in ("all", "edge", "interior"):
        for k in ("median", "p99", "max"):
            if band in mu:
                row[f"mu_rel_{band}_{k}"] = mu[band][k]
    if mu:
        row["mu_parity_mismatch"] = mu["parity_mismatch"]
    for metric in ("nmse", "dssim"):
        for ch, v in ((summary.get("image") or {}).get(metric) or {}).items():
            row[f"{metric}_{ch}"] = v
    row.update(flat_columns(summary.get("disk")))
    check = summary.get("reference_check", {}).get("all")
    if check:  # the reference's actual error on pixels checked through mpmath
        for k in ("pixels", "status_mismatches", "median_rad", "max_rad", "over_bound"):
            row[f"ref_check_{k}"] = check.get(k)
    for n, v in summary["status_counts_reference"].items():
        row[f"ref_{n}"] = v
    for n, v in summary["status_counts_fast"].items():
        row[f"fast_{n}"] = v
    return row


def progress(it, enabled, desc, total=None):
    """it, with a tqdm progress bar when enabled."""
    if not enabled:
        return it
    from tqdm.auto import tqdm

    return tqdm(it, desc=desc, total=total, unit="unit", leave=False)


def resolve_renderers(args, default=DEFAULT_CONFIGS) -> dict:
    """The renderers a command runs, {name: renderer}: its --config and --renderer values
    (one lookup, `benchmarks.renderers.resolve`; `default` when neither is given), with the
    --set overrides applied, checked before any work."""
    names = list(getattr(args, "config", None) or []) + list(getattr(args, "renderer", None) or [])
    return renderers.resolve(names or list(default), getattr(args, "set", None))


def catalogue_entries(scene_args, size, disk=False, overrides=()) -> list:
    """The catalogue entries named (names or TOML paths; all when none), at size (w, h) or
    their own; disk scenes where disk is True; overrides: fields set in every scene
    (`_catalogue.load`)."""
    names = scene_args or cat.names()
    w, h = size if size else (None, None)
    ov = [cat.parse_override(o) if isinstance(o, str) else o for o in overrides or ()]
    return [cat.load(n, width=w, height=h, disk=disk, overrides=ov) for n in names]


def frames(entries):
    """(entry, index, scene, scene hash) for every frame of the entries."""
    for e in entries:
        for i, s in enumerate(e.frames):
            yield e, i, s, e.hashes[i]


def file_stem(frame_name: str) -> str:
    """A frame's name as a file stem: "fall-crossing[4]" -> "fall-crossing-4", "disk/orbit" ->
    "disk-orbit"."""
    return frame_name.replace("[", "-").replace("]", "").replace("/", "-")


def pixel_rad(s: sc.Scene) -> float:
    """The angle one pixel subtends at the image centre (vertical), rad: converts angular
    errors to pixels in figures."""
    return 2 * math.tan(math.radians(float(s.camera.fov_deg)) / 2) / s.camera.height


_check_mem: dict = {}


def reference_check(s, ref, hsh, band):
    """`_truth.reference_check` of a frame's reference render (the default reference of
    `reference_result`), once per (scene hash, band) in a process: it is the same for every
    renderer compared on the frame (mpmath on ~128 pixels, 0.2 s; compare ran it once per
    renderer)."""
    key = (hsh, band)
    if key not in _check_mem:
        _check_mem[key] = _truth.reference_check(s, ref, seed=int(hsh[:8], 16), band=band)
    return _check_mem[key]


_mag_mem: dict = {}


def reference_magnification(s, hsh):
    """`reference.magnification` of a frame, once per scene hash in a process (8 reference
    renders of the frame; only for renderers that return a magnification)."""
    if hsh not in _mag_mem:
        _mag_mem[hsh] = reference.magnification(s)
    return _mag_mem[hsh]


def compare_frame(store, s, hsh, name, renderer, band, cache, maps_dir=None, images_dir=None,
                  gate=False, renders=None):  # fmt: skip
    """One (frame, renderer) comparison against the reference, stored (or reused).
    maps_dir: write the EXR error map; images_dir: also both renders, each as the files of a
    render (`diskio.write_render`) in <images_dir>/<renderer>/<file stem>/, for figures.
    A renderer that declines the frame is recorded with its reason ("refused"), one that
    raises or returns what the interface does not allow with the error ("error").
    gate=True computes only what the gate judges (benchmarks/commands/_regress.py): no check of the
    reference through mpmath (~0.3 s a frame), no per-pixel bound of the reference (its
    compile and run are most of a frame's cost at CI size; the "conditioned" band then uses
    the estimate from dphi), no warm second render. renders: a dict that receives the
    renderer's render as "fast" when one is made (the gate's own-rounding reuses it)."""
    ident = renderers.identity(renderer)
    key = {
        "cmd": "compare",
        "scene_hash": hsh,
        "frame": s.name,
        "renderer": unit_identity(renderer),
        "band": band,
        "reference_check": None if gate else _truth.SAMPLE,
        "gate": gate,
    }
    fn = file_stem(s.name)
    got = store.get(f"{name}-{s.name}", key)
    ref_dir = os.path.join(images_dir, "reference", fn) if images_dir else None
    want = images_dir and not os.path.isfile(os.path.join(ref_dir, "image.exr"))
    if got is not None and not want:
        return got
    ref = reference_result(s, hsh, cache_dir=cache, uncertainty=not gate)
    timing = {}
    fast, refused, error = renderers.render_frame(renderer, s, timing)
    if renders is not None:
        renders["fast"] = fast
    if fast is not None and not gate:  # the frame's time warm: a second call, not scored
        timing["render_warm_s"] = renderers.rerender_seconds(renderer, s)
    if images_dir:
        info = {"scene": s.name, "scene_hash": hsh, "format_version": FORMAT_VERSION}
        diskio.write_render(ref_dir, ref, dict(info, renderer="reference"))
        fast_info = dict(info, renderer=ident, config_name=name, refused=refused, error=error)
        diskio.write_render(os.path.join(images_dir, name, fn), fast, fast_info)
        if getattr(s, "disk", None) is not None:  # each order's image apart (the report's)
            for who, res in (("reference", ref), (name, fast)):
                if res is not None and getattr(res, "disk_radius", None) is not None:
                    img, chans = order_images(s, res)
                    diskio.write_image(os.path.join(images_dir, who, fn, "orders.exr"), img,
                                       channels=chans)  # fmt: skip
    if got is not None:
        return got
    summary = None
    # how well the truth itself is known here: sampled pixels through mpmath (issue 17)
    check = None if gate else reference_check(s, ref, hsh, band)
    if fast is not None:
        mag = reference_magnification(s, hsh) if fast.magnification is not None else None
        summary, maps = metrics.compare(ref, fast, band=band, ref_magnification=mag)
        if getattr(s, "disk", None) is not None:  # by crossing order (None: no crossings)
            de = maps["delta_e"] if summary["delta_e_2000"] is not None else None
            summary["disk"], disk_maps = disk_compare(s, ref, fast, band, delta_e=de)
            maps.update(disk_maps)
        if check is not None:
            summary["reference_check"] = check
        if maps_dir:
            img, chans = metrics.error_image(maps)
            diskio.write_image(
                os.path.join(maps_dir, name, f"{fn}.exr"),
                img,
                channels=chans,
                metadata={"scene": s.name, "scene_hash": hsh, "config": name},
            )
    obj = {
        "frame": s.name,
        "scene_hash": hsh,
        "config_name": name,
        "renderer": ident,
        "config": ident["config"],
        "refused": refused,
        "error": error,
        "summary": summary,
        "reference_check": check,
        "file_stem": fn,
        "pixel_rad": pixel_rad(s),
        # wall times of the renderer's render(scene), arrays on the host: the scored call
        # (a JIT renderer's first call at a size includes compiling) and a second, warm one
        "render_s": timing.get("render_s"),
        "render_warm_s": timing.get("render_warm_s"),
        # on a scene with sky.shift = "doppler": whether the renderer returned g (scored as
        # g_rel), or ignored the shift (its colour is then the unshifted sky, against the
        # reference's shifted colour); None on other scenes and for a render that did not come
        "g_scored": None if s.sky.shift != "doppler" or fast is None else fast.g is not None,
    }
    return store.put(f"{name}-{s.name}", key, obj)
