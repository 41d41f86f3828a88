"""The file route, for renderers outside Python (README, "Validating your renderer"):

- `export DIR [SCENE...] [--size WxH]` writes, per catalogue frame, DIR/<frame>/scene.toml
  (the frame as a scene file), camera.json (every convention stated: observer, 4-velocity,
  tetrad, pixel centres, units, what to answer), rays.exr (float32 channels alpha, dir.x,
  dir.y, dir.z, rest.right, rest.up, rest.forward) and rays.npz (the same in float64), and
  DIR/frames.json (the frames and their scene hashes);
- a renderer answers with DIR/<frame>/answer.exr (channels status, landing.x, landing.y,
  landing.z, optional R, G, B, g, magnification and dir.x, dir.y, dir.z), or answer.npz
  (status (H, W), landing (H, W, 3), optional colour, g, magnification, dir), or
  unsupported.txt (its reason);
- `score DIR --name NAME [--version V] [--out OUT]` scores the answers as `compare` scores a
  renderer in the process (`FileRenderer` is a renderer of the interface, and the frames go
  through `harness._core.compare_frame`), after checking the camera: returned dir.* channels must
  match the export within `DIR_TOL` before any geodesic is judged."""

import io
import json
import math
import os
import sys

import numpy as np

import diskio
import scene as sc
from scene import Status

from .. import renderers
from ..harness import _core as hz

FORMAT = "bh-validation-files"
FORMAT_VERSION = 1
# A returned viewing direction may differ from the exported one by this angle: float32
# channels round each component to 6e-8 relative, a unit vector's direction to ~1e-7 rad; a
# camera whose pixels differ by more (a half-pixel shift is 1e-3 rad at 1080p) is not the
# suite's camera, and every error it would show would be a convention, not the geodesics.
DIR_TOL = 1e-6


def toml_text(data: dict) -> str:
    """A scene dict (tables of scalars and lists of scalars) as TOML text."""

    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, int):
            return str(v)
        if isinstance(v, float):
            if math.isnan(v):
                return "nan"
            if math.isinf(v):
                return "inf" if v > 0 else "-inf"
            return repr(v)
        if isinstance(v, str):
            return json.dumps(v)  # a TOML basic string
        if isinstance(v, list | tuple):
            return "[" + ", ".join(value(x) for x in v) + "]"
        raise ValueError(f"cannot write {v!r} ({type(v).__name__}) as TOML.")

    lines = [f"{k} = {value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if isinstance(v, dict):
            lines += ["", f"[{k}]"] + [f"{kk} = {value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines).lstrip("\n") + "\n"


def rays(s) -> dict:
    """Per pixel (H, W), float64: alpha (angle between the viewing direction and the direction
    of the centre in the observer's rest space, as `reference.deflection` takes it), the
    rest-frame direction (right, up, forward) and dir = its image through the tetrad's
    spatial vectors in global Cartesian (Kerr-Schild) axes."""
    d = np.asarray(sc.pixel_directions(s.camera, np.float64))
    E = np.asarray(sc.tetrad(s.observer), np.float64)[1:, 1:]  # spatial parts of e_i
    g = d @ E
    # the direction of the centre is the standard basis's forward (scene.tetrad, Def. 13)
    alpha = np.arctan2(np.hypot(d[..., 0], d[..., 1]), d[..., 2])
    return {"alpha": alpha, "rest": d, "dir": g}


def camera_json(e, i, s, hsh) -> dict:
    """Every convention a renderer needs to reproduce the frame's rays, stated explicitly."""
    o, cam = s.observer, s.camera
    tet = np.asarray(sc.tetrad(o), np.float64)
    x = np.asarray(o.position(), np.float64)
    return {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "frame": s.name,
        "scene": e.name,
        "frame_index": i,
        "scene_hash": hsh,
        "units": f"G = c = 1; lengths in units of the Schwarzschild radius, R = {float(s.R)!r}",
        "coordinates": "global Cartesian x, y, z of Kerr-Schild coordinates (t, x, y, z), the "
        "hole at the origin, regular across r = R (docs/physics.md §2); latitude theta, "
        "longitude phi: x = r cos(theta) cos(phi), y = r cos(theta) sin(phi), "
        "z = r sin(theta)",
        "observer": {
            "kind": o.kind,
            "r": float(o.r),
            "theta_latitude": float(o.theta),
            "phi": float(o.phi),
            "position_xyz": x.tolist(),
            "u_components": "(v, r, theta-hat, phi-hat): Eddington-Finkelstein v and r, "
            "orthonormal angular components",
            "u": np.asarray(o.u, np.float64).tolist(),
            "u_kerr_schild_txyz": tet[0].tolist(),
        },
        "tetrad": {
            "rows": ["u", "e_right", "e_up", "e_forward"],
            "components": "contravariant Kerr-Schild (t, x, y, z)",
            "vectors": tet.tolist(),
            "forward": "the direction of the centre at zero yaw, pitch and roll (thesis Def. "
            "13); up: the projection of +theta-hat",
        },
        "camera": {
            "width": cam.width,
            "height": cam.height,
            "fov_deg": float(cam.fov_deg),
            "fov_definition": "vertical field of view of a pinhole camera",
            "yaw_deg": float(cam.yaw_deg),
            "pitch_deg": float(cam.pitch_deg),
            "roll_deg": float(cam.roll_deg),
            "pixel_centre": "column i from the left, row j from the top (row 0 = top): "
            "X = (2 (i + 1/2)/W - 1) (W/H) tan(fov/2), Y = (1 - 2 (j + 1/2)/H) tan(fov/2); "
            "camera ray (X, Y, 1) normalised, rotated by roll (about forward), pitch (about "
            "right), yaw (about up), in that order, into (right, up, forward) of the tetrad",
            "up_vector": "e_up (rotated with the camera)",
        },
        "sky": {
            "r_sphere": float(s.r_sphere) if math.isfinite(float(s.r_sphere)) else "inf",
            "texture": "as scene.toml says (procedural: scene.procedural_texture)",
        },
        "rays": {
            "files": ["rays.exr (float32)", "rays.npz (float64)"],
            "alpha": "rad: angle between the viewing direction and the direction of the "
            "centre in the rest space (as reference.deflection takes it)",
            "rest.right, rest.up, rest.forward": "the unit viewing direction in the rest frame",
            "dir.x, dir.y, dir.z": "the viewing direction written in the global Cartesian "
            "axes through the tetrad's spatial vectors: sum of rest_k e_k[x, y, z] (unit in "
            "the rest frame, not necessarily in the Euclidean norm of x, y, z)",
        },
        "answer": {
            "answer.exr": "float channels status (the codes below), landing.x, landing.y, "
            "landing.z (unit direction from the centre to where the backward ray meets the "
            "sky sphere, global Cartesian), optional R, G, B (linear sRGB) and dir.x, dir.y, "
            "dir.z (checked against rays.exr), g (the frequency ratio nu_observed / "
            "nu_emitted, scored where the sky has shift = 'doppler'), magnification (the "
            "signed dOmega_view / dOmega_sky per pixel, scored against the reference's)",
            "answer.npz": "arrays status (H, W), landing (H, W, 3), optional colour "
            "(H, W, 3), g (H, W), magnification (H, W), dir (H, W, 3)",
            "unsupported.txt": "the reason the renderer declines the frame",
        },
        "status_codes": {st.name: int(st) for st in Status},
        **_disk_json(s),
    }


def _disk_json(s) -> dict:
    """camera.json's "disk" section on a scene with a [disk] (issue 34): the disk and the
    crossings an answer may carry, scored by crossing order; {} without a disk."""
    disk = getattr(s, "disk", None)
    if disk is None:
        return {}
    K = int(disk.max_order) + 1
    return {"disk": {
        "plane": "z = 0 of the global Cartesian axes (the equatorial plane), a thin disk "
        f"from r_inner = {float(disk.r_inner)!r} to r_outer = {float(disk.r_outer)!r}",
        "orders": f"k = 0 .. {K - 1}: the backward ray's k-th crossing of z = 0 (its orbital "
        "angle from the observer phi_0 + k pi, phi_0 in [0, pi)); 0 the direct image, 1 the "
        "lensing ring, 2 the photon ring",
        "opacity": disk.opacity, "emission": disk.emission, "shift": disk.shift,
        "max_order": int(disk.max_order),
        "answer.npz": f"optional arrays disk_radius (H, W, {K}) (units of R; NaN where the ray "
        f"has ended before crossing k), disk_phi (H, W, {K}) (the crossing's azimuth "
        "atan2(y, x), rad), disk_hit (H, W, K) (bool: on the disk; default r_inner <= r <= "
        "r_outer), disk_g (H, W, K) (nu_obs / nu_emit of the disk's matter, > 0 on the disk)",
        "answer.exr": "optional float channels disk_radius.k<k>, disk_phi.k<k>, disk_g.k<k> "
        "and disk_hit.k<k> (0/1) for each k, as answer.npz's",
        "scored": "by crossing order (compare.csv's disk_k<k>_* columns); without R, G, B "
        "the harness composites the crossings over the sky as the reference does",
    }}  # fmt: skip


def export(out, entries, refs=None) -> list:
    """Write the file route's inputs for every frame of the entries; returns frames.json's
    list. refs: how each entry was named (a catalogue name, "disk/<name>", a TOML path),
    recorded so that `score` loads it the same way (default: the entries' names)."""
    index = []
    ref_of = dict(zip([id(e) for e in entries], refs or [e.name for e in entries], strict=True))
    for e, i, s, hsh in hz.frames(entries):
        stem = hz.file_stem(s.name)
        d = os.path.join(out, stem)
        data = e.data[i] if e.data else None
        if data is None:
            raise ValueError(f"scene {e.name!r} has no scene data to export.")
        diskio.write_text(os.path.join(d, "scene.toml"), toml_text(data))
        diskio.write_json(os.path.join(d, "camera.json"), camera_json(e, i, s, hsh))
        r = rays(s)
        chans = np.concatenate([r["alpha"][..., None], r["dir"], r["rest"]], axis=-1)
        names = ("alpha", "dir.x", "dir.y", "dir.z", "rest.right", "rest.up", "rest.forward")
        diskio.write_image(
            os.path.join(d, "rays.exr"),
            chans.astype(np.float32),
            channels=names,
            metadata={"frame": s.name, "scene_hash": hsh},
        )
        buf = io.BytesIO()
        np.savez_compressed(buf, alpha=r["alpha"], dir=r["dir"], rest=r["rest"])
        diskio.write_bytes(os.path.join(d, "rays.npz"), buf.getvalue())
        index.append(
            {
                "frame": s.name,
                "file_stem": stem,
                "scene": ref_of[id(e)],
                "index": i,
                "scene_hash": hsh,
            }  # fmt: skip
        )
    return index


class FileRenderer:
    """The answers in an exported folder as a renderer of the interface: `render(scene)`
    reads DIR/<frame>/answer.exr or answer.npz, `supports(scene)` unsupported.txt."""

    def __init__(self, folder, name, version="files"):
        self.folder, self.name, self.version = folder, name, version

    def _dir(self, scene):
        return os.path.join(self.folder, hz.file_stem(scene.name))

    def supports(self, scene):
        p = os.path.join(self._dir(scene), "unsupported.txt")
        if os.path.isfile(p):
            with open(p) as f:
                return f.read().strip() or "unsupported.txt (no reason given)"
        return True

    def render(self, scene):
        """The frame's answer as a checked `scene.RenderResult`, or RendererError naming the
        answer file and what is wrong with it (the file route's own failures: no answer, a
        missing channel, the camera, then the interface's checks of shapes, codes and
        landings)."""
        d = self._dir(scene)
        try:
            path, res = self._read(scene, d)
        except renderers.RendererError as e:
            raise renderers.RendererError(f"answer rejected: {e}") from None
        try:
            return renderers.check_result(scene, res)
        except renderers.RendererError as e:
            raise renderers.RendererError(f"answer rejected: {path}: {e}") from None

    def _read(self, scene, d):
        npz, exr = os.path.join(d, "answer.npz"), os.path.join(d, "answer.exr")
        if os.path.isfile(npz):
            path = npz
            try:
                with np.load(npz) as z:
                    res = {k: z[k] for k in z.files}
            except (OSError, ValueError) as e:
                raise renderers.RendererError(f"{npz}: unreadable: {e}") from None
        elif os.path.isfile(exr):
            path = exr
            img, names, _ = diskio.read_image(exr)
            chan = {n: img[..., k] for k, n in enumerate(names)}
            need = ("status", "landing.x", "landing.y", "landing.z")
            missing = [n for n in need if n not in chan]
            if missing:
                raise renderers.RendererError(
                    f"{exr}: channels {missing} missing (has {list(names)})."
                )
            res = {
                "status": chan["status"],
                "landing": np.stack([chan[f"landing.{c}"] for c in "xyz"], axis=-1),
            }
            if all(c in chan for c in "RGB"):
                res["colour"] = np.stack([chan[c] for c in "RGB"], axis=-1)
            for key in ("g", "magnification"):
                if key in chan:
                    res[key] = chan[key]
            if all(f"dir.{c}" in chan for c in "xyz"):
                res["dir"] = np.stack([chan[f"dir.{c}"] for c in "xyz"], axis=-1)
            res.update(_disk_channels(scene, chan))
        else:
            raise renderers.RendererError(
                f"no answer in {d}: answer.exr, answer.npz or unsupported.txt expected."
            )
        if "dir" in res:  # the camera first: a convention, not the geodesics
            want = rays(scene)["dir"]
            got = np.asarray(res["dir"], np.float64)
            if got.shape != want.shape:
                raise renderers.RendererError(
                    f"{path}: dir has shape {got.shape}, not {want.shape}."
                )
            u = want / np.linalg.norm(want, axis=-1, keepdims=True)
            v = got / np.linalg.norm(got, axis=-1, keepdims=True)
            err = sc.angle_between(u, v)
            worst = float(np.nanmax(np.where(np.isfinite(err), err, np.inf)))
            if not worst <= DIR_TOL:
                j = np.unravel_index(np.argmax(np.where(np.isfinite(err), err, np.inf)), err.shape)
                raise renderers.RendererError(
                    f"{path}: camera mismatch: the returned viewing directions differ from the "
                    "export "
                    f"by up to {worst:.3g} rad (pixel {tuple(int(k) for k in j)}; allowed "
                    f"{DIR_TOL:g}): check the pixel centres, the fov and the tetrad in "
                    "camera.json."
                )
        return path, res


def _disk_channels(scene, chan) -> dict:
    """The disk's crossings from answer.exr's channels <field>.k<k> (k = 0 .. max_order),
    stacked (H, W, K); disk_hit read as > 0.5; {} where the answer has none."""
    disk = getattr(scene, "disk", None)
    if disk is None:
        return {}
    K = int(disk.max_order) + 1
    out = {}
    for field in ("disk_radius", "disk_phi", "disk_g", "disk_hit"):
        names = [f"{field}.k{k}" for k in range(K)]
        have = [n in chan for n in names]
        if any(have) and not all(have):
            raise renderers.RendererError(
                f"channels {[n for n, h in zip(names, have, strict=True) if not h]} missing "
                f"(the disk's {field} needs one channel per order k = 0 .. {K - 1})."
            )
        if all(have):
            v = np.stack([np.asarray(chan[n], np.float64) for n in names], axis=-1)
            out[field] = v > 0.5 if field == "disk_hit" else v
    return out


def load_index(folder) -> list:
    p = os.path.join(folder, "frames.json")
    try:
        with open(p) as f:
            doc = json.load(f)
    except FileNotFoundError:
        raise ValueError(f"{folder!r} has no frames.json: write it with `export`.") from None
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"{p!r} is unreadable: {e}") from None
    if doc.get("format") != FORMAT or doc.get("format_version") != FORMAT_VERSION:
        raise ValueError(
            f"{p!r} was not written by this export (format {FORMAT} v{FORMAT_VERSION})."
        )
    return doc["frames"], tuple(doc["size"]) if doc.get("size") else None


def scored_frames(folder):
    """(entry, index, scene, hash) for each exported frame, rebuilt from the catalogue at the
    exported size and checked against the exported hash."""
    frames, size = load_index(folder)
    entries = {}
    for fr in frames:
        if fr["scene"] not in entries:
            entries[fr["scene"]] = hz.catalogue_entries([fr["scene"]], size, disk=True)[0]
        e = entries[fr["scene"]]
        i = fr["index"]
        if e.hashes[i] != fr["scene_hash"]:
            raise ValueError(
                f"frame {fr['frame']!r}: exported with scene hash {fr['scene_hash']}, the "
                f"catalogue now gives {e.hashes[i]}: export again."
            )
        yield e, i, e.frames[i], e.hashes[i]


def run_export(args) -> int:
    entries = hz.catalogue_entries(args.scene, args.size, disk=True)
    index = export(args.folder, entries, list(args.scene) if args.scene else None)
    size = list(args.size) if args.size else None
    diskio.write_json(
        os.path.join(args.folder, "frames.json"),
        {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "size": size,
            "provenance": diskio.provenance(),
            "frames": index,
        },
    )
    print(f"exported {len(index)} frame(s) to {args.folder}/ (camera.json says what to answer)")
    return 0


def run_score(args) -> int:
    from ..harness import _compare

    rend = renderers.validate(FileRenderer(args.folder, args.name, args.version), args.name)
    units = list(scored_frames(args.folder))
    store = hz.Store(args.out, fresh=True)  # the answers may change between runs
    cache = os.path.join(args.out, "reference-cache")
    results = []
    for e, _i, s, h in hz.progress(units, args.progress, "score", len(units)):
        r = hz.compare_frame(store, s, h, rend.name, rend, args.band, cache, None, None)
        results.append(dict(r, scene=e.name))
    _compare.report(args.out, results, store, "score")
    rejected = [r["frame"] for r in results if r["error"]]
    if rejected:  # exit 1: an answer the interface does not allow is a failure, not a result
        print(f"score: {len(rejected)} of {len(results)} frame(s) rejected: "
              f"{', '.join(rejected)}", file=sys.stderr)  # fmt: skip
        return 1
    return 0
