"""`ring [--config C]... [--renderer M:O]... [--width N] [--size WxH]`: the photon ring
measured, GHW's bands and each renderer's images by crossing order against the reference's
and the Lyapunov limit (`_ring`)."""

from ..harness._args import common_arguments

HELP = "the photon ring: GHW's bands, widths and flux by order, the Lyapunov limit"


def arguments(p):
    common_arguments(p, "ring", size=(160, 90))
    p.add_argument("--width", type=int, default=8192,
                   help="pixels of each radial cut (default 8192)")  # fmt: skip
    p.add_argument("--ring-size", type=int, default=512,
                   help="pixels across the frame zoomed on the rings (default 512)")  # fmt: skip


def run(args) -> int:
    from ._ring import run as ring

    return ring(args)
