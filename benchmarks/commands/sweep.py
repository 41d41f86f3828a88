"""`sweep [--scene S] [--factors ...] [--timing-size WxH]`: work-precision and its Pareto
front."""

from ..harness._args import SWEEP_FACTORS, common_arguments, parse_size, positive_int

HELP = "work-precision sweep and its Pareto front"


def arguments(p):
    p.add_argument("--scene", default="typical")
    common_arguments(p, "sweep", size=(320, 180), configs=False)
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


def run(args) -> int:
    from ._sweep import run as sweep

    return sweep(args)
