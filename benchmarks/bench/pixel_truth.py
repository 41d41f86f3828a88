"""How often the pixel truth's error bar holds (`make bench`, issue 30; docs/physics.md §17):
`reference.render_pixels` at spp 16 and 64 against a dense estimate of the same pixels (spp
1024 from another seed, its own standard error 4 to 8 times smaller), on a star-field sky and
on the smooth procedural sky, >= 10^4 pixels each. Coverage = the fraction of pixel-channels
(and of pixels, all three channels at once) with |truth - dense| <= k sqrt(se^2 + se_dense^2),
k = 1, 2, 3, over the lit pixel-channels (dense > 0), and the z-scores' tails: the collapsed-
strata se is conservative in expectation (E se^2 >= Var), not per pixel, where a star falls in
no sample or in one. Writes <out>/pixel_truth.json."""

import argparse
import os
import sys
import time

import jax

jax.config.update("jax_enable_x64", True)

import numpy as np  # noqa: E402

import diskio  # noqa: E402
import reference  # noqa: E402
import scene as sc  # noqa: E402

from ..commands._antialias import STARS_SKY  # noqa: E402
from ..harness._args import parse_size  # noqa: E402

SKIES = {"stars": STARS_SKY, "procedural": {"texture": "procedural", "texture_width": 2048}}
KS = (1.0, 2.0, 3.0)


def truth_scene(sky: str, size, sky_fields=None) -> sc.Scene:
    """A static observer at 6 R under the sky (`SKIES`, with `sky_fields` changed), sky sphere
    at 50 R, 60 deg field with the shadow's edge in view (the antialias study's sky, a frame
    of its own)."""
    return sc.from_dict(
        {
            "sky": {"r_sphere": 50.0, **SKIES[sky], **(sky_fields or {})},
            "observer": {"kind": "canonic", "r": 6.0},
            "camera": {"width": size[0], "height": size[1], "fov_deg": 60.0, "yaw_deg": 10.0},
        },
        name=f"pixel-truth-{sky}",
    )


def coverage(truth, dense) -> dict:
    """Coverage of truth's error bar against the dense estimate (module docstring)."""
    d = truth.colour - dense.colour
    s = np.sqrt(truth.colour_se**2 + dense.colour_se**2)
    lit = dense.colour > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(s > 0, np.abs(d) / s, np.where(d == 0, 0.0, np.inf))
    out = {
        "pixel_channels_lit": int(lit.sum()),
        "pixels": int(d.shape[0] * d.shape[1]),
        "zero_se_but_differs": int(np.sum(lit & (truth.colour_se == 0) & (d != 0))),
    }
    for k in KS:
        out[f"within_{k:g}se_channels"] = float(np.mean(z[lit] <= k))
        px = np.all((z <= k) | ~lit, axis=-1) & lit.any(axis=-1)
        out[f"within_{k:g}se_pixels"] = float(px.sum() / max(int(lit.any(axis=-1).sum()), 1))
    out["z_p99"] = float(np.percentile(z[lit], 99)) if lit.any() else None
    out["z_max"] = float(np.max(z[lit])) if lit.any() else None
    # the ratio of the mean squared error to the mean claimed variance over lit channels:
    # at most 1 in expectation for a conservative bar (what the estimator promises)
    out["mse_over_mean_var"] = float(np.sum(d[lit] ** 2) / np.sum(s[lit] ** 2))
    return out


def measure(size, spps=(16, 64), dense_spp=1024, skies=tuple(SKIES), sky_fields=None) -> dict:
    out = {"size": list(size), "dense_spp": dense_spp, "skies": {}}
    for sky in skies:
        s = truth_scene(sky, size, sky_fields)
        t0 = time.perf_counter()
        dense = reference.render_pixels(s, dense_spp, seed=1000)
        row = {"dense_s": time.perf_counter() - t0, "spp": {}}
        for spp in spps:
            row["spp"][str(spp)] = coverage(reference.render_pixels(s, spp, seed=1), dense)
            c = row["spp"][str(spp)]
            print(
                f"{sky:10s} spp {spp:4d}: within 1/2/3 se {c['within_1se_channels']:.3f} / "
                f"{c['within_2se_channels']:.3f} / {c['within_3se_channels']:.3f} of "
                f"{c['pixel_channels_lit']} lit pixel-channels (pixels, all channels: "
                f"{c['within_2se_pixels']:.3f} at 2 se); z p99 {c['z_p99']:.2f}, max "
                f"{c['z_max']:.3g}; mse / mean var {c['mse_over_mean_var']:.2f}"
            )
        out["skies"][sky] = row
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.bench.pixel_truth")
    ap.add_argument("--out", default="reports/out/bench", help="output folder")
    ap.add_argument("--size", type=parse_size, default=(128, 80), help="WIDTHxHEIGHT (>= 1e4 px)")
    ap.add_argument("--dense-spp", type=int, default=1024, help="the dense estimate's spp")
    args = ap.parse_args(argv)
    diskio.check_out_dir(args.out)
    doc = {"provenance": diskio.provenance(), **measure(args.size, dense_spp=args.dense_spp)}
    path = os.path.join(args.out, "pixel_truth.json")
    diskio.write_json(path, doc)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
