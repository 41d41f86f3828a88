"""`render SCENE [--renderer reference|fast|M:O] [--config C]`: every frame of one scene."""

from ..harness._args import common_arguments

HELP = "render one scene (catalogue name or TOML file)"


def arguments(p):
    p.add_argument("scene")
    p.add_argument(
        "--renderer",
        default="reference",
        help="'reference' (default), 'fast' (the --config), or a renderer: "
        "package.module:object, file.py:object or a registered name",
    )
    common_arguments(p, "render", configs=False)
    p.add_argument("--config", default="sigma", help="built-in renderer for --renderer fast")
    p.add_argument("--set", action="append", metavar="NAME.FIELD=VALUE")


def run(args) -> int:
    from ._rendercmd import run as render

    return render(args)
