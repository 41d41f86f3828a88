"""`cone [--config C]... [--size N] [--wide WxH]`: the thesis's §7.3 artifact, the error cone
around the direction of motion."""

from ..harness._args import parse_size

HELP = "the thesis's §7.3 artifact: the error cone around the motion"


def arguments(p):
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


def run(args) -> int:
    from ._cone import run as cone

    return cone(args)
