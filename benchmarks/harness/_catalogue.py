"""The scene catalogue: named TOML scenes in `benchmarks/scenes/` (README, "Scene catalogue").

A catalogue file is a scene file (README, "Scene files") plus an optional `[sequence]` table,
`field = "section.key"` and `values = [...]`, which makes it a frame sequence: one scene per
value; or `field = ["section.key", ...]` and `values = [[v1, v2, ...], ...]`, one value of
each field per frame (a static observer's radius and the direction of its shadow's edge,
say). Sizes are overridden per run (`width`, `height`), so the same catalogue serves CI (tiny)
and papers (full size)."""

import copy
import dataclasses
import hashlib
import json
import os
import tomllib

import numpy as np

import scene as sc

BENCHMARKS_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))  # benchmarks/
SCENE_DIR = os.path.join(BENCHMARKS_DIR, "scenes")  # package data


@dataclasses.dataclass(frozen=True)
class Entry:
    """One catalogue scene: its frames (one Scene, or one per sequence value), the values of
    the sequence field (None for a single scene), and a hash per frame of everything that
    defines it (parameters, size, texture bytes), and each frame's parsed scene data."""

    name: str
    description: str
    frames: tuple
    field: str | tuple | None  # a tuple of fields when each frame sets several
    values: tuple | None  # per frame the value, or the tuple of values of the fields
    hashes: tuple
    data: tuple = ()  # each frame's scene as parsed TOML (a dict), what its hash covers

    @property
    def is_sequence(self) -> bool:
        return self.field is not None


def names() -> list:
    """The catalogue's scene names (`benchmarks.catalogue_names`).

    **Returns:**

    The names (str), sorted: the TOML files of `benchmarks/scenes/` without their suffix.
    """
    return sorted(f[:-5] for f in os.listdir(SCENE_DIR) if f.endswith(".toml"))


def disk_names() -> list:
    """The disk catalogue's scene names, "disk/<name>", sorted: the TOML files of
    `benchmarks/scenes/disk/` (their frames are named so: the sky's "orbit" and the disk's
    "disk/orbit" are two frames)."""
    folder = os.path.join(SCENE_DIR, "disk")
    return sorted(f"disk/{f[:-5]}" for f in os.listdir(folder) if f.endswith(".toml"))


def _description(path):
    lines = []
    with open(path) as f:
        for line in f:
            if not line.startswith("#"):
                break
            lines.append(line[1:].strip())
    return " ".join(lines)


def scene_hash(data: dict, texture) -> str:
    """sha256 of the scene's parsed TOML (canonical JSON) and its texture's bytes."""
    h = hashlib.sha256(json.dumps(data, sort_keys=True, default=repr).encode())
    t = np.ascontiguousarray(np.asarray(texture))
    h.update(str(t.shape).encode() + str(t.dtype).encode())
    h.update(t.tobytes())
    return h.hexdigest()[:16]


def _set(data, field, value, what="sequence.field", sections=("observer", "camera", "sky",
                                                                 "spacetime")):  # fmt: skip
    sec, _, key = field.partition(".")
    if not key or sec not in sections:
        raise ValueError(
            f"{what} must be 'section.key' with section one of {', '.join(sections)}; got "
            f"{field!r}."
        )
    data.setdefault(sec, {})[key] = value


def parse_override(text: str) -> tuple:
    """ "section.key=value" (compare --scene-set) -> (field, value), the value read as a TOML
    value (3, 1.5, true, "opaque"; a bare word as a string)."""
    field, eq, value = text.partition("=")
    if not eq or not field.strip():
        raise ValueError(f"--scene-set takes SECTION.KEY=VALUE (e.g. disk.max_order=1); got "
                         f"{text!r}.")  # fmt: skip
    try:
        v = tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        v = value.strip()
    return field.strip(), v


def _override(data, overrides, path):
    """Every scene's fields set by --scene-set (before its [sequence]); a disk field on a
    scene without a [disk] is refused (it would make one)."""
    for field, value in overrides:
        if field.startswith("disk.") and "disk" not in data:
            raise ValueError(f"--scene-set {field}: scene {path!r} has no [disk].")
        _set(data, field, value, "--scene-set",
             ("observer", "camera", "sky", "spacetime", "disk"))  # fmt: skip


def load(name_or_path: str, *, width: int | None = None, height: int | None = None,
         disk: bool = False, overrides=()) -> Entry:  # fmt: skip
    """A catalogue scene by name (see `names()`; the disk catalogue's as "disk/<name>") or a
    TOML file path, at the given size. A scene with a [disk] only with disk=True (compare and
    regress, which judge it by crossing order, and the commands that time frames).
    overrides: (field, value) pairs set in the scene first (`parse_override`; compare
    --scene-set), e.g. ("disk.max_order", 1) for a renderer of one crossing."""
    if os.path.isfile(name_or_path):
        path = name_or_path
    else:
        path = os.path.join(SCENE_DIR, f"{name_or_path}.toml")
        if not os.path.isfile(path):
            raise ValueError(
                f"unknown scene {name_or_path!r}: neither a file nor a catalogue name; "
                f"catalogue: {', '.join(names())}."
            )
    name = os.path.splitext(os.path.basename(path))[0]
    if not os.path.isfile(name_or_path) and "/" in name_or_path:  # the disk catalogue's
        name = f"{os.path.dirname(name_or_path)}/{name}"  # "disk/orbit" beside the sky's "orbit"
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"scene file {path!r} is not valid TOML: {e}") from None
    seq = data.pop("sequence", None)
    if "disk" in data and not disk:  # sweep, horizon, shift, antialias: the sky's only
        raise ValueError(
            f"scene {path!r} has a [disk]: this command judges the sky only; compare and "
            "regress judge disk scenes by crossing order (disk/<name>), export and score take "
            "them through files, timing --scene disk/<name> times their frame."
        )
    _override(data, overrides, path)
    for key, val in (("width", width), ("height", height)):
        if val is not None:
            if isinstance(val, bool) or not isinstance(val, int) or val < 1:
                raise ValueError(f"{key} must be an integer >= 1, got {val!r}.")
            data.setdefault("camera", {})[key] = val
    field = values = None
    variants = [data]
    if seq is not None:
        if not isinstance(seq, dict) or set(seq) != {"field", "values"}:
            raise ValueError(
                f"[sequence] in {path!r} must have exactly 'field' and 'values', got {seq!r}."
            )
        field, values = seq["field"], seq["values"]
        if not isinstance(values, list) or not values:
            raise ValueError(f"sequence.values in {path!r} must be a non-empty list.")
        fields = field if isinstance(field, list) else [field]
        if not fields or not all(isinstance(f, str) for f in fields):
            raise ValueError(
                f"sequence.field in {path!r} must be 'section.key' or a non-empty list of "
                f"them, got {field!r}."
            )
        variants = []
        for i, v in enumerate(values):
            vs = v if isinstance(field, list) else [v]
            if not isinstance(vs, list) or len(vs) != len(fields):
                raise ValueError(
                    f"sequence.values[{i}] in {path!r} must be a list of {len(fields)} values "
                    f"(one per field of {fields}), got {v!r}."
                )
            d = copy.deepcopy(data)
            for f, x in zip(fields, vs, strict=True):
                _set(d, f, x)
            variants.append(d)
        field = field if isinstance(field, str) else tuple(fields)
        values = tuple(tuple(v) if isinstance(v, list) else v for v in values)
    base = os.path.dirname(os.path.abspath(path))
    frames, hashes, problems = [], [], []
    for i, d in enumerate(variants):
        frame_name = name if field is None else f"{name}[{i}]"
        try:
            s = sc.from_dict(d, base_dir=base, name=frame_name)
        except sc.SceneError as e:
            # Every frame is checked; each problem once, with the frames it was found in.
            for p in e.problems:
                problems.append((frame_name, p))
            continue
        frames.append(s)
        hashes.append(scene_hash(d, s.sky.texture))
    if problems:
        by_msg: dict = {}
        for frame_name, p in problems:
            by_msg.setdefault(p, []).append(frame_name)
        raise sc.SceneError(
            [f"{p} ({', '.join(f)})" if field is not None else p for p, f in by_msg.items()],
            source=f"scene {name!r} ({path})",
        )
    data = tuple(copy.deepcopy(d) for d in variants)
    return Entry(name, _description(path), tuple(frames), field, values, tuple(hashes), data)
