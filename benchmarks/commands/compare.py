"""`compare [SCENE...] [--config C]... [--renderer M:O]... [--band K] [--images]`: renderers
against the reference, per pixel, on catalogue frames."""

from ..harness._args import common_arguments

HELP = "fast path against the reference, per pixel"


def arguments(p):
    p.add_argument(
        "scene",
        nargs="*",
        help="catalogue names or TOML files (default: all); disk/<name> for the disk "
        "catalogue's, judged by crossing order too",
    )
    common_arguments(p, "compare")
    p.add_argument("--band", type=int, default=2, help="edge band width, pixels")
    p.add_argument(
        "--scene-set",
        action="append",
        metavar="SECTION.KEY=VALUE",
        help="set one field in every scene named (repeatable; before its [sequence]), e.g. "
        "disk.max_order=1 for a renderer of one crossing",
    )
    p.add_argument("--fresh", action="store_true", help="recompute stored results")
    p.add_argument(
        "--images",
        action="store_true",
        help="also write both renders and status maps (EXR) under images/",
    )


def run(args) -> int:
    """Every (frame, renderer) of the scenes named (default: the catalogue) against the
    reference: compare.json, compare.csv, maps/<renderer>/<frame>.exr (images/ with
    --images); a rerun reuses what is stored."""
    import os

    from ..harness import _core as hz
    from ..harness._compare import report

    cfgs = hz.resolve_renderers(args)
    entries = hz.catalogue_entries(args.scene, args.size, disk=True,  # disk/<name>: by order
                                   overrides=args.scene_set)  # fmt: skip
    store = hz.Store(args.out, fresh=args.fresh)
    cache = os.path.join(args.out, "reference-cache")
    units = [(e, s, h, n, c) for e, _, s, h in hz.frames(entries) for n, c in cfgs.items()]
    results = []
    for e, s, h, n, c in hz.progress(units, args.progress, "compare", len(units)):
        r = hz.compare_frame(
            store,
            s,
            h,
            n,
            c,
            args.band,
            cache,
            os.path.join(args.out, "maps"),
            os.path.join(args.out, "images") if args.images else None,
        )
        results.append(dict(r, scene=e.name))
    return report(args.out, results, store, "compare")
