"""Command-line argument types and process start-up, shared by the harness CLI and the bench
scripts. Imports nothing heavy: `cpu_devices` must run before JAX starts."""

import argparse
import os
import sys

# The factors `sweep --factors` varies (benchmarks.commands._sweep): FastConfig fields one at a
# time, the per-pixel "exact" variant, and the reference's rtol.
SWEEP_FACTORS = (
    "table_size",
    "step",
    "scheme",
    "root",
    "interp",
    "grading",
    "dtype",
    "exact",
    "rtol",
)


def common_arguments(p, out, size=None, configs=True):
    """The arguments the harness's commands share: --out (default reports/out/<out>), --size,
    --no-progress and, with configs, the renderers (--config, --renderer, --set)."""
    p.add_argument("--out", default=f"reports/out/{out}", help="output folder")
    p.add_argument(
        "--size",
        type=parse_size,
        default=size,
        help="WIDTHxHEIGHT, overrides the scenes' own size",
    )
    p.add_argument("--no-progress", dest="progress", action="store_false")
    if configs:
        p.add_argument("--config", action="append", help="built-in renderer by name (repeatable)")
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


def parse_size(text):
    """argparse type: "WIDTHxHEIGHT" -> (width, height), positive integers."""
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"size must be WIDTHxHEIGHT with positive integers, e.g. 640x360; got {text!r}."
        ) from None
    if w < 1 or h < 1:
        raise argparse.ArgumentTypeError(f"size must be positive, got {text!r}.")
    return w, h


def positive_int(text):
    """argparse type: an integer >= 1."""
    try:
        v = int(text)
    except ValueError:
        v = 0
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}.")
    return v


def cpu_devices(n):
    """Ask XLA CPU for n devices (it runs one device's program on one core; the reference and
    fastpath.display split their work over the local devices). XLA reads the flag when JAX
    starts, so it is set only in a process that has not imported JAX yet (`python -m
    benchmarks timing`, the bench scripts; not a caller's process); XLA_FLAGS already naming a
    count wins."""
    flags = os.environ.get("XLA_FLAGS", "")
    if n > 1 and "jax" not in sys.modules and "xla_force_host_platform_device_count" not in flags:
        os.environ["XLA_FLAGS"] = f"{flags} --xla_force_host_platform_device_count={n}".strip()
