"""`python -m benchmarks <command>`: the harness (README, "Benchmark harness"): the parser and
`main` only. Each command is a module with `run(args) -> int` (`COMMANDS`), imported after the
arguments are parsed and XLA's CPU device count is set, since JAX reads that when it starts.

Commands: scenes, render, compare, sweep, horizon, geodesics, timing, regress, export, score,
conformance, cone, drift, shift, antialias.
Every command writes JSON (with provenance) and CSV under --out; every finished unit of work
is stored atomically under <out>/results/ and reused by a rerun (resume; --fresh
recomputes). Ctrl-C keeps what is finished. Exit codes: 0 done, 1 regression found, 2 bad
input, 130 interrupted."""

import argparse
import importlib
import os
import sys

from ._args import SWEEP_FACTORS, cpu_devices, parse_size, positive_int

COMMANDS = {  # command -> the module of benchmarks that runs it
    "scenes": "_catalogue",
    "render": "_render",
    "compare": "_compare",
    "sweep": "_sweep",
    "horizon": "_horizon",
    "geodesics": "_geodesics",
    "timing": "_timing",
    "regress": "_regress",
    "export": "_files",
    "score": "_files",
    "conformance": "_conformance",
    "cone": "_cone",
    "drift": "_drift",
    "shift": "_shiftcmd",
    "antialias": "_antialias",
}
RUNNERS = {"export": "run_export", "score": "run_score"}  # commands whose function is not run


def parser():
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = ap.add_subparsers(dest="cmd", required=True)

    def common(p, out, size=None, configs=True):
        p.add_argument("--out", default=f"reports/out/{out}", help="output folder")
        p.add_argument(
            "--size",
            type=parse_size,
            default=size,
            help="WIDTHxHEIGHT, overrides the scenes' own size",
        )
        p.add_argument("--no-progress", dest="progress", action="store_false")
        if configs:
            p.add_argument(
                "--config", action="append", help="built-in renderer by name (repeatable)"
            )
            p.add_argument(
                "--renderer",
                action="append",
                metavar="M:O",
                help="renderer as package.module:object, file.py:object or a name registered "
                "in the entry-point group bh_validation.renderers (repeatable; "
                "README, 'Validating your renderer')",
            )
            p.add_argument(
                "--set",
                action="append",
                metavar="NAME.FIELD=VALUE",
                help="override one field of a configuration (repeatable)",
            )

    p = sub.add_parser("scenes", help="list the scene catalogue")

    p = sub.add_parser("render", help="render one scene (catalogue name or TOML file)")
    p.add_argument("scene")
    p.add_argument(
        "--renderer",
        default="reference",
        help="'reference' (default), 'fast' (the --config), or a renderer: "
        "package.module:object, file.py:object or a registered name",
    )
    common(p, "render", configs=False)
    p.add_argument("--config", default="sigma", help="built-in renderer for --renderer fast")
    p.add_argument("--set", action="append", metavar="NAME.FIELD=VALUE")

    p = sub.add_parser("compare", help="fast path against the reference, per pixel")
    p.add_argument("scene", nargs="*", help="catalogue names or TOML files (default: all)")
    common(p, "compare")
    p.add_argument("--band", type=int, default=2, help="edge band width, pixels")
    p.add_argument("--fresh", action="store_true", help="recompute stored results")
    p.add_argument(
        "--images",
        action="store_true",
        help="also write both renders and status maps (EXR) under images/",
    )

    p = sub.add_parser("sweep", help="work-precision sweep and its Pareto front")
    p.add_argument("--scene", default="typical")
    common(p, "sweep", size=(320, 180), configs=False)
    p.add_argument(
        "--renderer",
        action="append",
        metavar="M:O",
        help="also sweep this renderer: its base point and each value of its `knobs` (repeatable)",
    )
    p.add_argument("--factors", help=f"comma-separated subset of {','.join(SWEEP_FACTORS)}")
    p.add_argument(
        "--timing-size",
        type=parse_size,
        help="WxH at which fast-path frames are timed (default --size); the "
        "reference's points are timed at --size",
    )
    p.add_argument("--repeats", type=positive_int, default=3)
    p.add_argument("--band", type=int, default=2)
    p.add_argument("--fresh", action="store_true")

    p = sub.add_parser("horizon", help="errors against r/R - 1, blockiness, shadow jitter")
    common(p, "horizon", size=(160, 90))
    p.add_argument("--max-k", type=positive_int, default=6, help="eps = 10^-1 .. 10^-k")
    p.add_argument("--frames", type=positive_int, default=41, help="trajectory frames")
    p.add_argument(
        "--trajectory-size", type=parse_size, help="WxH of the trajectory (default --size)"
    )
    p.add_argument("--band", type=int, default=2)
    p.add_argument("--fresh", action="store_true")

    p = sub.add_parser("geodesics", help="scheme errors along typical geodesics (Fig. 4.2)")
    p.add_argument("--out", default="reports/out/geodesics")
    p.add_argument("--r-obs", type=float, default=4.0)
    p.add_argument("--r-sphere", type=float, default=50.0)
    p.add_argument(
        "--psi-deg",
        default="30,34.5,60,120",
        help="angles to the direction of centre (deg); 34.5 winds near the edge",
    )
    p.add_argument("--max-phi-pi", type=float, default=6.0, help="phi range in units of pi")
    p.add_argument("--no-progress", dest="progress", action="store_false")

    p = sub.add_parser("cone", help="the thesis's §7.3 artifact: the error cone around the motion")
    p.add_argument("--out", default="reports/out/cone", help="output folder")
    p.add_argument(
        "--config", action="append", help="psi-table configuration (repeatable; default: "
        "thesis, thesis-f16, thesis-gpu, thesis-gpu-f16)",
    )  # fmt: skip
    p.add_argument("--size", type=int, default=201, help="pixels across the resolved cone (odd)")
    p.add_argument(
        "--wide", type=parse_size, default=(320, 180), help="WxH of the frames for Fig. 7"
    )
    p.add_argument("--no-progress", dest="progress", action="store_false")

    p = sub.add_parser("drift", help="the §6 trajectories against the exact worldlines")
    p.add_argument("--out", default="reports/out/drift", help="output folder")
    p.add_argument(
        "--dtau", type=float, action="append", help="proper time per frame, R (repeatable)"
    )
    p.add_argument("--size", type=parse_size, default=(96, 54), help="WxH of the frames")
    p.add_argument("--config", help="fast-path configuration for the frames (default sigma)")
    p.add_argument("--no-progress", dest="progress", action="store_false")

    p = sub.add_parser("shift", help="the frequency shift along the fall: g and CIEDE2000")
    p.add_argument("scene", nargs="*", help="scenes with sky.shift = 'doppler' (default: "
                   "fall-doppler)")  # fmt: skip
    p.add_argument("--out", default="reports/out/shift", help="output folder")
    p.add_argument("--size", type=parse_size, default=(160, 90), help="WxH of the frames")
    p.add_argument(
        "--config", action="append", help="fast-path configuration (repeatable; default: "
        "sigma, thesis)",
    )  # fmt: skip
    p.add_argument("--band", type=int, default=2, help="edge band width, pixels")
    p.add_argument("--points", type=int, default=29, help="radii along the fall for g(r)")
    p.add_argument("--no-progress", dest="progress", action="store_false")

    p = sub.add_parser(
        "antialias", help="a star field's aliasing and flicker along trajectories, against the "
        "pixel integral",
    )  # fmt: skip
    p.add_argument("--trajectory", action="append", help="fall, orbit (repeatable; default both)")
    p.add_argument("--out", default="reports/out/antialias", help="output folder")
    p.add_argument("--size", type=parse_size, default=(160, 90), help="WxH of the frames")
    p.add_argument("--frames", type=int, default=16, help="frames per trajectory (>= 2)")
    p.add_argument("--spp", type=int, default=64, help="the truth's samples per pixel "
                   "(the square of an even integer)")  # fmt: skip
    p.add_argument("--config", default="sigma", help="the unfiltered and supersampled methods' "
                   "configuration")  # fmt: skip
    p.add_argument("--footprint-config", default="sigma-footprint",
                   help="the footprint method's configuration")  # fmt: skip
    p.add_argument("--timing-size", type=parse_size, default=(1920, 1080),
                   help="WxH at which each method's frame is timed")  # fmt: skip
    p.add_argument("--repeats", type=positive_int, default=5, help="warm timing runs")
    p.add_argument("--band", type=int, default=2, help="edge band width, pixels")
    p.add_argument("--no-progress", dest="progress", action="store_false")

    p = sub.add_parser("timing", help="ms and fps per frame against the 16 ms budget")
    p.add_argument("--scene", default="typical")
    common(p, "timing", size=(1920, 1080))
    p.add_argument("--repeats", type=positive_int, default=15)
    p.add_argument(
        "--cpu-devices",
        type=positive_int,
        default=1,
        help="XLA CPU devices over which fastpath.frame splits a sigma frame's rows "
        "(default 1: XLA already spreads one device's loops over the cores, and a program "
        "that is not split, such as the thesis's frame, runs slower on several; measured in "
        "docs/performance.md; applies when this command starts JAX)",
    )

    p = sub.add_parser("regress", help="CI gate: recompute the baselines, fail on regressions")
    p.add_argument("scene", nargs="*", help="subset of the catalogue (default: all)")
    common(p, "regress")
    p.add_argument(
        "--baselines",
        help="folder of the baselines, <renderer name>.json (default: the suite's own, which "
        "hold the built-in renderers only: a renderer of yours names its own folder)",
    )
    p.add_argument("--update", action="store_true", help="rewrite the baselines")
    p = sub.add_parser("conformance", help="a renderer's deflection on the committed ray set")
    p.add_argument("--out", default="reports/out/conformance", help="output folder")
    p.add_argument("--config", action="append", help="built-in renderer by name (repeatable)")
    p.add_argument("--renderer", action="append", metavar="M:O", help="renderer (repeatable)")
    p.add_argument("--set", action="append", metavar="NAME.FIELD=VALUE")
    p.add_argument("--require", metavar="TIER", help="exit 1 unless every regime taken meets it")
    p.add_argument(
        "--rays",
        metavar="NAME",
        help="the conformance set (default rays-v2, 2,875 rays: rays-v1's seven regimes plus "
        "static observers near the hole with the sky at infinity and rays within 4 ulps of "
        "the shadow's edge); rays-v1 is issue 18's 2,064 rays, frozen",
    )
    p.add_argument("--write-set", action="store_true", help="regenerate the ray set (maintainers)")
    p.add_argument("--no-progress", dest="progress", action="store_false")

    p = sub.add_parser(
        "export", help="the frames' rays and conventions, for renderers outside Python"
    )
    p.add_argument("folder", help="folder to write (one subfolder per frame)")
    p.add_argument("scene", nargs="*", help="catalogue names or TOML files (default: all)")
    p.add_argument("--size", type=parse_size, help="WIDTHxHEIGHT, overrides the scenes' size")
    p.add_argument("--no-progress", dest="progress", action="store_false")

    p = sub.add_parser("score", help="score the answers written into an exported folder")
    p.add_argument("folder", help="a folder written by export, with the renderer's answers")
    p.add_argument("--name", required=True, help="the renderer's name (names results)")
    p.add_argument("--version", default="files", help="the renderer's version")
    p.add_argument("--out", default="reports/out/score", help="output folder")
    p.add_argument("--band", type=int, default=2, help="edge band width, pixels")
    p.add_argument("--no-progress", dest="progress", action="store_false")
    return ap


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    if getattr(args, "cpu_devices", None):
        cpu_devices(args.cpu_devices)
    import jax  # after the device count: XLA reads it when JAX starts

    jax.config.update("jax_enable_x64", True)  # program entry: before any array exists
    try:
        import reference

        reference.initialize_from_env()  # jax.distributed when BH_COORDINATOR etc. are set
        import diskio

        band = getattr(args, "band", None)
        if band is not None and band < 0:  # before any work (it was found after the reference)
            raise ValueError(
                f"--band: the edge band width must be an integer >= 0 pixels, got {band}."
            )
        if getattr(args, "out", None) is not None:
            diskio.check_out_dir(args.out)  # before any work: exit 2 naming path and reason
        if args.cmd == "export":
            diskio.check_out_dir(args.folder, "export folder")
        command = importlib.import_module(f"{__package__}.{COMMANDS[args.cmd]}")
        return getattr(command, RUNNERS.get(args.cmd, "run"))(args)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"\ninterrupted: finished results are kept under {getattr(args, 'out', '.')}; "
            "rerun the same command to resume.",
            file=sys.stderr,
        )
        return 130
    except BrokenPipeError:
        # the reader went away (`bh-validate scenes | head`): not an error of the suite;
        # stdout is pointed at devnull so that Python's exit flush does not fail again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
