"""`timing [--scene S] [--repeats N] [--cpu-devices K]`: ms and fps per frame against the
16 ms budget."""

from ..harness._args import common_arguments, positive_int

HELP = "ms and fps per frame against the 16 ms budget"


def arguments(p):
    p.add_argument("--scene", default="typical")
    common_arguments(p, "timing", size=(1920, 1080))
    p.add_argument("--repeats", type=positive_int, default=15)
    p.add_argument(
        "--cpu-devices",
        type=positive_int,
        default=1,
        help="XLA CPU devices over which fastpath.display splits a sigma frame's rows "
        "(default 1: XLA already spreads one device's loops over the cores, and a program "
        "that is not split, such as the thesis's frame, runs slower on several; measured in "
        "docs/performance.md; applies when this command starts JAX)",
    )


def run(args) -> int:
    from ._budget import run as timing

    return timing(args)
