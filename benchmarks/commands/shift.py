"""`shift [SCENE...]`: the frequency shift along the fall through the horizon, g and
CIEDE2000."""

from ..harness._args import parse_size

HELP = "the frequency shift along the fall: g and CIEDE2000"


def arguments(p):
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


def run(args) -> int:
    from ._shiftcmd import run as shift

    return shift(args)
