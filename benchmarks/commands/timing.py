"""`timing [--scene S] [--repeats N] [--cpu-devices K]`: ms and fps per frame against the
16 ms budget. S may be a disk scene ("disk/m87": the disk catalogue, or a TOML path): the
renderers that draw disks are timed, the others listed as refused with their reason."""

from ..harness._args import common_arguments, positive_int

HELP = "ms and fps per frame against the 16 ms budget"


def arguments(p):
    p.add_argument("--scene", default="typical",
                   help="a catalogue scene, a disk catalogue scene as disk/<name>, or a TOML "
                   "path (default typical)")  # fmt: skip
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
