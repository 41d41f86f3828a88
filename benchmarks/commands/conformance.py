"""`conformance --renderer M:O [--rays NAME] [--require TIER]`: a renderer's `deflection` on
a shipped conformance ray set, or its `radius_at` on the disk crossing set (`--rays
disk-v1`)."""

HELP = "a renderer's deflection (or radius_at) on a committed ray set"


def arguments(p):
    p.add_argument("--out", default="reports/out/conformance", help="output folder")
    p.add_argument("--config", action="append", help="built-in renderer by name (repeatable)")
    p.add_argument("--renderer", action="append", metavar="M:O", help="renderer (repeatable)")
    p.add_argument("--set", action="append", metavar="NAME.FIELD=VALUE")
    p.add_argument("--require", metavar="TIER", help="exit 1 unless every regime taken meets it")
    p.add_argument(
        "--rays",
        metavar="NAME",
        help="the conformance set (default rays-v2, 2,875 rays: rays-v1's seven regimes plus "
        "static observers near the hole with the sky at infinity and rays within 4 ulps of "
        "the shadow's edge); rays-v1 is issue 18's 2,064 rays, frozen; disk-v1 is a set of disk "
        "crossings (k = 0, 1, 2 of rays-v2's rays, exact radii from mpmath), scored through the "
        "renderer's radius_at",
    )
    p.add_argument("--write-set", action="store_true", help="regenerate the ray set (maintainers)")
    p.add_argument("--no-progress", dest="progress", action="store_false")


def run(args) -> int:
    from ._conformance import DISK_SET_NAMES

    if args.rays in DISK_SET_NAMES:  # disk crossings, scored through radius_at (issue 34)
        from ._disk_conformance import run as disk

        return disk(args, args.rays)
    from ._conformance import run as conformance

    return conformance(args)
