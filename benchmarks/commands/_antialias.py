"""`antialias`: aliasing of a star field measured along trajectories (issue 21, docs/physics.md
§17; the thesis's §7.3: single-pixel stars "cause medium noise while the image changes").

Per trajectory (the catalogue's fall through the horizon and its circular orbit, resampled to
--frames frames, under the star-field sky `scene._stars`), per frame:

- the truth of each pixel: the reference's pixel integral with its standard error
  (`reference.render_pixels`, --spp samples), and the reference's magnification
  (`reference.magnification`, with its error bound);
- each method's colour: "unfiltered" (the configuration, one bilinear read per pixel),
  "ss2" / "ss3" / "ss4" (the same configuration at k = 2, 3, 4 times the size in each axis,
  averaged over k x k blocks on the device: regular supersampling) and "footprint" (the sky
  filtered over each pixel's lensed footprint, --footprint-config, `fastpath._footprint`);
- colour error against the truth: CIEDE2000 of the tone-mapped images (`diskio.tone_map`, what
  a viewer sees of the HDR stars) and the normalised MSE of the linear ones;
- the magnification's error (footprint): |mu / mu_ref - 1| by band (within --band pixels of a
  status edge, or not), and the pixels whose parity (sign of mu) disagrees.

Over the trajectory, flicker: with D(t) = Y(t + 1) - Y(t) the frame-to-frame change of the
tone-mapped luminance on pixels that see the sphere in both frames (truth coverage 1),
flicker = sum |D_method - D_truth|^2 / sum |D_truth|^2 (how much of the change is not the
truth's), beside the variation ratio sum |D_method|^2 / sum |D_truth|^2 and the truth's own
noise floor sum 2 se^2 / sum |D_truth|^2 (its sampling error's share).

Timing: each method's warm median per frame at --timing-size (default 1920x1080) on the
trajectories' first frames, the table built apart (it is per observer radius, not per pixel),
measured in the same run. Writes <out>/antialias.json, antialias.csv and, for the middle frame
of each trajectory, truth and method images (EXR, linear) under <out>/images/."""

import functools as ft
import os

import jax
import jax.numpy as jnp
import numpy as np

import diskio
import fastpath
import reference
import scene as sc
from scene import Status

from ..harness import _catalogue as cat
from ..harness import _core as hz
from ..harness import _metrics as metrics
from ..harness._output import write_results
from ..harness._timing import time_calls

STARS_SKY = {"texture": "stars", "texture_width": 2048, "stars": 200_000, "star_seed": 1}
# base catalogue scene, the field a trajectory moves, its first and last value
TRAJECTORIES = {
    "fall": ("fall-crossing", "observer.r", 2.0, 0.5),
    "orbit": ("orbit", "observer.psi_deg", 40.0, 52.0),
}
METHODS = ("unfiltered", "ss2", "ss3", "ss4", "footprint")
SUPERSAMPLE = {"ss2": 2, "ss3": 3, "ss4": 4}


def trajectory_scenes(name: str, frames: int, size, sky=None) -> list:
    """The trajectory's scenes: the base catalogue scene with the star-field sky (or `sky`'s
    fields), its moving field at `frames` evenly spaced values, at size (w, h)."""
    if name not in TRAJECTORIES:
        raise ValueError(f"unknown trajectory {name!r}; known: {sorted(TRAJECTORIES)}.")
    base, field, lo, hi = TRAJECTORIES[name]
    data = cat.load(base).data[0]
    sec, _, key = field.partition(".")
    out = []
    for i, v in enumerate(np.linspace(lo, hi, frames)):
        d = {k: dict(v2) if isinstance(v2, dict) else v2 for k, v2 in data.items()}
        d["sky"] = {**d.get("sky", {}), **(sky or STARS_SKY)}
        d[sec] = {**d.get(sec, {}), key: float(v)}
        d["camera"] = {**d.get("camera", {}), "width": size[0], "height": size[1]}
        out.append(sc.from_dict(d, name=f"{name}-stars[{i}]"))
    return out


def resized(s: sc.Scene, k: int) -> sc.Scene:
    """The scene with a camera k times as wide and high (same angles): its pixel centres are
    the k x k regular sub-pixel samples of the original's pixels."""
    c = s.camera
    cam = sc.Camera(c.width * k, c.height * k, c.fov_deg, c.yaw_deg, c.pitch_deg, c.roll_deg)
    return sc.Scene(s.spacetime, s.observer, s.sky, cam, name=s.name)


def block_mean(img, k: int):
    """(k H, k W, c) -> (H, W, c): the mean over k x k blocks (on the device, in the image's
    dtype, as a GPU resolves a supersampled target; numpy in, numpy out)."""
    return np.asarray(_block_mean(jnp.asarray(img), k))


@ft.partial(jax.jit, static_argnums=1)
def _block_mean(img, k: int):
    h, w = img.shape[0] // k, img.shape[1] // k
    return img.reshape(h, k, w, k, -1).mean(axis=(1, 3))


def _method_render(s: sc.Scene, method: str, config: str, fp_config: str, table=None):
    """(colour on the device (H, W, 3), result) of one method on a scene (module doc); result
    is the unfiltered or footprint render (status, landing, magnification), None for ss."""
    if method in SUPERSAMPLE:
        k = SUPERSAMPLE[method]
        r = fastpath.render(resized(s, k), config, table=table)
        return _block_mean(jnp.asarray(r.colour), k), None
    r = fastpath.render(s, fp_config if method == "footprint" else config, table=table)
    return r.colour, r


def method_colour(s: sc.Scene, method: str, config: str, fp_config: str, table=None):
    """`_method_render` with the colour as a float64 numpy array."""
    c, r = _method_render(s, method, config, fp_config, table)
    return np.asarray(c, np.float64), r


def luminance(rgb):
    """Luminance Y of linear sRGB (..., 3) (the shipped sRGB matrix's Y row)."""
    return np.asarray(rgb) @ sc.spectral_data()["rgb_to_xyz"][1]


VISIBLE = 1.0 / 255.0  # a pixel is lit where either image's display luminance reaches 1 level


def colour_errors(truth, img) -> dict:
    """CIEDE2000 of the tone-mapped images (median, p99, max over every pixel, and median,
    p99 over the lit pixels: either image's display luminance >= 1/255, the stars and what
    they spread into) and the NMSE of the linear ones (mean over R, G, B)."""
    dt, di = diskio.tone_map(truth), diskio.tone_map(img)
    de = metrics.delta_e_2000(dt, di)
    lit = (luminance(dt) >= VISIBLE) | (luminance(di) >= VISIBLE)
    dl = de[lit]
    n = metrics.nmse(truth, img)
    return {
        "dE2000": {
            "median": float(np.median(de)),
            "p99": float(np.percentile(de, 99)),
            "max": float(de.max()),
            "lit_median": float(np.median(dl)) if dl.size else None,
            "lit_p99": float(np.percentile(dl, 99)) if dl.size else None,
        },  # fmt: skip
        "lit_pixels": int(lit.sum()),
        "nmse": float(np.mean(n)),
    }


def flicker(truths, ses, images, coverages) -> dict:
    """Flicker of a method over consecutive frames (module doc)."""
    num = var = den = floor = 0.0
    for t in range(len(truths) - 1):
        on = (coverages[t] == 1.0) & (coverages[t + 1] == 1.0)
        yt = [luminance(diskio.tone_map(truths[t + i]))[on] for i in (0, 1)]
        ym = [luminance(diskio.tone_map(images[t + i]))[on] for i in (0, 1)]
        d_t, d_m = yt[1] - yt[0], ym[1] - ym[0]
        num += float(np.sum((d_m - d_t) ** 2))
        var += float(np.sum(d_m**2))
        den += float(np.sum(d_t**2))
        # the truth's sampling error in display luminance: se scaled by the tone map's slope
        # at the pixel (d/dL of L/(1+L) = 1/(1+L)^2), both frames
        for i in (0, 1):
            L = luminance(truths[t + i])[on]
            se = luminance(ses[t + i])[on] / (1.0 + np.maximum(L, 0.0)) ** 2
            floor += float(np.sum(se**2))
    if den == 0:
        return {"flicker": None, "variation_ratio": None, "truth_noise_floor": None}
    return {"flicker": num / den, "variation_ratio": var / den, "truth_noise_floor": floor / den}


def magnification_errors(ref_mag, res, band: int) -> dict:
    """|mu / mu_ref - 1| by band, parity mismatches and the reference's own relative error
    (`_metrics.magnification_error`, as compare scores it), where the reference's stencil and
    the method's pixel both reach the sphere; edges are those of either map."""
    st = np.asarray(res.status)
    on = st == Status.SPHERE
    edge = metrics.edge_band(np.where(ref_mag.ok, 0, 1), st, band)
    summary, _ = metrics.magnification_error(ref_mag, res, on, edge)
    return {"pixels": int(np.sum(on & ref_mag.ok)), **summary}


def time_method(s, method, config, fp_config, repeats: int) -> dict:
    """One method's frame at s's size (`_timing.time_calls`: warm median, first call and
    peak memory apart), the table built before: it is per observer radius, not per pixel."""
    cfg = fp_config if method == "footprint" else config
    table = fastpath.make_table(float(s.observer.r), float(s.r_sphere), float(s.R), cfg)

    def once():  # the resolve of a supersampled frame on the device, not a host copy
        return _method_render(s, method, config, fp_config, table)[0]

    t = time_calls(once, repeats)
    return {
        "frame_ms": 1e3 * t["warm_median_s"],
        "first_call_s": t["first_call_s"],
        "runs_ms": [1e3 * r for r in t["warm_runs_s"]],
        "host_peak_mib": t["host_peak_mib"],
        "size": [s.camera.width, s.camera.height],
    }


def _check(args):
    if args.frames < 2:
        raise ValueError(f"--frames must be >= 2 (flicker compares consecutive frames), got "
                         f"{args.frames}.")  # fmt: skip
    cfg = hz.fast_config(args.config)
    fcfg = hz.fast_config(args.footprint_config, "--footprint-config")
    if getattr(cfg, "footprint", "none") != "none":  # only sigma configurations filter
        raise ValueError(f"--config {args.config!r} filters its footprint; name an unfiltered "
                         "configuration (the footprint method is --footprint-config).")  # fmt: skip
    if getattr(fcfg, "footprint", "none") == "none":
        raise ValueError(f"--footprint-config {args.footprint_config!r} has footprint='none'; "
                         "name one with footprint='aniso' (sigma-footprint).")  # fmt: skip
    reference.pixel_strata(args.spp)  # the spp rule, before any work
    for t in args.trajectory or []:
        if t not in TRAJECTORIES:
            raise ValueError(f"unknown trajectory {t!r}; known: {sorted(TRAJECTORIES)}.")


def run(args) -> int:
    _check(args)
    names = args.trajectory or list(TRAJECTORIES)
    doc = {"size": list(args.size), "spp": args.spp,
           "frames": args.frames, "config": args.config,
           "footprint_config": args.footprint_config, "sky": STARS_SKY, "band": args.band,
           "methods": list(METHODS), "trajectories": {}}  # fmt: skip
    rows = []
    for name in names:
        scenes = trajectory_scenes(name, args.frames, args.size)
        truths, ses, covs, imgs = [], [], [], {m: [] for m in METHODS}
        per_frame = {m: [] for m in METHODS}
        mags = []
        for i, s in enumerate(scenes):
            truth = reference.render_pixels(s, args.spp, seed=i)
            truths.append(truth.colour)
            ses.append(truth.colour_se)
            covs.append(truth.coverage)
            ref_mag = reference.magnification(s)
            tables = {
                c: fastpath.make_table(float(s.observer.r), float(s.r_sphere), float(s.R), c)
                for c in (args.config, args.footprint_config)
            }
            for m in METHODS:
                cfg = args.footprint_config if m == "footprint" else args.config
                img, res = method_colour(s, m, args.config, args.footprint_config, tables[cfg])
                imgs[m].append(img)
                per_frame[m].append({"frame": s.name, **colour_errors(truth.colour, img)})
                if m == "footprint":
                    mags.append(magnification_errors(ref_mag, res, args.band))
            if i == len(scenes) // 2:
                _write_images(args.out, name, s, truth, {m: imgs[m][-1] for m in METHODS})
            if args.progress:
                print(f"  {s.name}: truth se median "
                      f"{float(np.median(truth.colour_se)):.2e}", flush=True)  # fmt: skip
        traj = {"scenes": [s.name for s in scenes], "methods": {}, "magnification": mags,
                "truth_se_median": float(np.median(np.stack(ses)))}  # fmt: skip
        for m in METHODS:
            fl = flicker(truths, ses, imgs[m], covs)
            summary = {
                "dE2000_p99_mean": float(np.mean([f["dE2000"]["p99"] for f in per_frame[m]])),
                "dE2000_lit_median_mean": _mean([f["dE2000"]["lit_median"] for f in per_frame[m]]),
                "dE2000_lit_p99_mean": _mean([f["dE2000"]["lit_p99"] for f in per_frame[m]]),
                "nmse_mean": float(np.mean([f["nmse"] for f in per_frame[m]])),
                **fl,
            }
            traj["methods"][m] = {"frames": per_frame[m], "summary": summary}
        if args.timing_size:
            s0 = trajectory_scenes(name, 2, args.timing_size)[0]
            for m in METHODS:
                traj["methods"][m]["timing"] = time_method(
                    s0, m, args.config, args.footprint_config, args.repeats
                )
        doc["trajectories"][name] = traj
        for m in METHODS:
            sm = traj["methods"][m]["summary"]
            tm = traj["methods"][m].get("timing", {})
            size = "x".join(map(str, tm["size"])) if tm else None
            rows.append({"trajectory": name, "method": m, **sm,
                         "frame_ms": tm.get("frame_ms"), "timing_size": size})  # fmt: skip
    for r in rows:
        ms = f"{r['frame_ms']:8.1f} ms" if r["frame_ms"] is not None else ""
        fl = f"{r['flicker']:.3f}" if r["flicker"] is not None else "-"
        lit = r["dE2000_lit_median_mean"]
        lit = f"{lit:6.2f}" if lit is not None else "     -"
        print(f"{r['trajectory']:6s} {r['method']:10s} dE2000 p99 {r['dE2000_p99_mean']:6.2f} "
              f"lit median {lit}  NMSE {r['nmse_mean']:.3f}  flicker {fl}  {ms}")  # fmt: skip
    for name in names:
        for mg in doc["trajectories"][name]["magnification"][:1]:
            a = mg["all"]
            print(f"{name:6s} magnification |mu/mu_ref - 1| median {a['median']:.1e} p99 "
                  f"{a['p99']:.1e} ({mg['pixels']} px, first frame), parity mismatches "
                  f"{mg['parity_mismatch']}")  # fmt: skip
    write_results(args.out, "antialias", doc, rows)
    return 0


def _mean(values):
    v = [x for x in values if x is not None]
    return float(np.mean(v)) if v else None


def _write_images(out, name, s, truth, imgs):
    folder = os.path.join(out, "images", name)
    meta = {"scene": s.name}
    diskio.write_image(os.path.join(folder, "truth.exr"), truth.colour.astype(np.float32),
                       metadata=meta)  # fmt: skip
    diskio.write_image(os.path.join(folder, "truth_se.exr"), truth.colour_se.astype(np.float32),
                       metadata=meta)  # fmt: skip
    for m, img in imgs.items():
        diskio.write_image(os.path.join(folder, f"{m}.exr"), img.astype(np.float32),
                           metadata=meta)  # fmt: skip
