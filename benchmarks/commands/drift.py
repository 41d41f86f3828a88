"""`drift [--dtau X]... [--size WxH] [--config C]`: the thesis's §6 trajectories against the
exact worldlines."""

from ..harness._args import parse_size

HELP = "the §6 trajectories against the exact worldlines"


def arguments(p):
    p.add_argument("--out", default="reports/out/drift", help="output folder")
    p.add_argument(
        "--dtau", type=float, action="append", help="proper time per frame, R (repeatable)"
    )
    p.add_argument("--size", type=parse_size, default=(96, 54), help="WxH of the frames")
    p.add_argument("--config", help="fast-path configuration for the frames (default sigma)")
    p.add_argument("--no-progress", dest="progress", action="store_false")


def run(args) -> int:
    from ._drift import run as drift

    return drift(args)
