"""`compare [SCENE...] [--config C]... [--renderer M:O]... [--band K] [--images]`: renderers
against the reference, per pixel, on catalogue frames."""

from ..harness._args import common_arguments

HELP = "fast path against the reference, per pixel"


def arguments(p):
    p.add_argument("scene", nargs="*", help="catalogue names or TOML files (default: all)")
    common_arguments(p, "compare")
    p.add_argument("--band", type=int, default=2, help="edge band width, pixels")
    p.add_argument("--fresh", action="store_true", help="recompute stored results")
    p.add_argument(
        "--images",
        action="store_true",
        help="also write both renders and status maps (EXR) under images/",
    )


def run(args) -> int:
    from ..harness._compare import run as compare

    return compare(args)
