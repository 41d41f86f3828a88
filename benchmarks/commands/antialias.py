"""`antialias`: a star field's aliasing and flicker along trajectories, against the pixel
integral."""

from ..harness._args import parse_size, positive_int

HELP = "a star field's aliasing and flicker along trajectories, against the pixel integral"


def arguments(p):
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


def run(args) -> int:
    from ._antialias import run as antialias

    return antialias(args)
