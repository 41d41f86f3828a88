"""`python -m benchmarks <command>`: the harness (README, "Benchmark harness"): the parser and
`main` only. Each command is a module of `benchmarks.commands` (`COMMANDS`) with its own
arguments and `run(args) -> int`, which imports what it runs after the arguments are parsed
and XLA's CPU device count is set, since JAX reads that when it starts.

Commands: scenes, render, compare, sweep, horizon, geodesics, cone, drift, shift, antialias,
timing, regress, conformance, export, score, ring.
Every command writes JSON (with provenance) and CSV under --out; every finished unit of work
is stored atomically under <out>/results/ and reused by a rerun (resume; --fresh
recomputes). Ctrl-C keeps what is finished. Exit codes: 0 done, 1 regression found, 2 bad
input, 130 interrupted."""

import argparse
import importlib
import os
import sys

from .commands import COMMANDS
from .harness._args import cpu_devices


def _command(name):
    return importlib.import_module(f"{__package__}.commands.{name}")


def parser():
    """The harness's parser: one subcommand per module of `benchmarks.commands`, each adding its
    own arguments."""
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name in COMMANDS:
        command = _command(name)
        command.arguments(sub.add_parser(name, help=command.HELP))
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
        return _command(args.cmd).run(args)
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
