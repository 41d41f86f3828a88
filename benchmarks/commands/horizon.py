"""`horizon [--max-k K] [--frames F] [--disk]`: errors against r/R - 1 (by crossing order
with --disk), blockiness, shadow jitter."""

from ..harness._args import common_arguments, parse_size, positive_int

HELP = "errors against r/R - 1, blockiness, shadow jitter"


def arguments(p):
    common_arguments(p, "horizon", size=(160, 90))
    p.add_argument("--max-k", type=positive_int, default=6, help="eps = 10^-1 .. 10^-k")
    p.add_argument("--frames", type=positive_int, default=41, help="trajectory frames")
    p.add_argument(
        "--trajectory-size", type=parse_size, help="WxH of the trajectory (default --size)"
    )
    p.add_argument("--band", type=int, default=2)
    p.add_argument("--fresh", action="store_true")
    p.add_argument(
        "--disk",
        action="store_true",
        help="every point with a thin disk (3-20 R, 10 deg below the observer), judged by "
        "crossing order: horizon-disk.json, horizon-disk.csv (no trajectory)",
    )


def run(args) -> int:
    from ._horizon import run as horizon

    return horizon(args)
