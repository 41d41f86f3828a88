"""`regress [SCENE...] [--baselines DIR] [--update]`: the CI gate, the baselines recomputed,
exit 1 on a regression."""

from ..harness._args import common_arguments

HELP = "CI gate: recompute the baselines, fail on regressions"


def arguments(p):
    p.add_argument("scene", nargs="*", help="subset of the catalogue (default: all)")
    common_arguments(p, "regress")
    p.add_argument(
        "--baselines",
        help="folder of the baselines, <renderer name>.json (default: the suite's own, which "
        "hold the built-in renderers only: a renderer of yours names its own folder)",
    )
    p.add_argument("--update", action="store_true", help="rewrite the baselines")


def run(args) -> int:
    from ._regress import run as regress

    return regress(args)
