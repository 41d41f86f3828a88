"""`python -m reference render [scene.toml] --out DIR`: reference render of a scene (the
embedded default when no file is given), written as the files of every render
(`diskio.write_render`): image.exr (linear), image.png (sRGB), status.png (colour-coded
fates), status.exr (the Status codes as floats) and render.json (status counts, timing,
provenance). Every file is written atomically."""

import argparse
import dataclasses
import sys
import time

import jax

jax.config.update("jax_enable_x64", True)  # program entry: before any array exists

import diskio
import reference
import scene as sc


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m reference",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("render", help="render a scene with the reference")
    r.add_argument("scene", nargs="?", help="TOML scene file (default: the embedded scene)")
    r.add_argument("--out", default="reports/out/demo", help="output folder")
    r.add_argument(
        "--formulation", default="elliptic", choices=("elliptic", "kerr_schild", "binet")
    )
    r.add_argument("--rtol", type=float, default=1e-12, help="ODE formulations only")
    r.add_argument("--width", type=int, help="override camera.width")
    r.add_argument("--height", type=int, help="override camera.height")
    r.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)

    try:
        reference.initialize_from_env()  # jax.distributed when BH_COORDINATOR etc. are set
        s = sc.load(args.scene) if args.scene else sc.default()
        if args.width is not None or args.height is not None:
            # `is None`, not `or`: --width 0 must reach the camera's own check, not mean "keep".
            cam = dataclasses.replace(
                s.camera,
                width=s.camera.width if args.width is None else args.width,
                height=s.camera.height if args.height is None else args.height,
            )
            s = dataclasses.replace(s, camera=cam)
        cfg = reference.ReferenceConfig(
            formulation=args.formulation, rtol=args.rtol, atol=args.rtol
        )
        diskio.check_out_dir(args.out)  # before the render: a bad folder fails at once
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    res = reference.render(s, cfg, progress=not args.no_progress)
    dt = time.perf_counter() - t0
    if jax.process_index() != 0:  # every process holds the whole frame; one writes it
        return 0
    info = {
        "scene": s.name,
        "renderer": "reference",
        "config": dataclasses.asdict(cfg),
        "seconds_including_compile": dt,
        "provenance": diskio.provenance(),
    }
    diskio.write_render(args.out, res, info)
    print(
        f"{s.name}: {s.camera.width}x{s.camera.height} in {dt:.1f} s "
        f"({args.formulation}); {res.counts()}; wrote {args.out}/"
        + ", ".join(diskio.IMAGE_FILES + ("render.json",))
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
