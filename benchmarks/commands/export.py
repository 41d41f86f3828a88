"""`export FOLDER [SCENE...]`: the frames' rays and conventions, for renderers outside Python
(the file route; `score` reads the answers back)."""

from ..harness._args import parse_size

HELP = "the frames' rays and conventions, for renderers outside Python"


def arguments(p):
    p.add_argument("folder", help="folder to write (one subfolder per frame)")
    p.add_argument("scene", nargs="*", help="catalogue names or TOML files (default: all)")
    p.add_argument("--size", type=parse_size, help="WIDTHxHEIGHT, overrides the scenes' size")
    p.add_argument("--no-progress", dest="progress", action="store_false")


def run(args) -> int:
    from ._file_route import run_export

    return run_export(args)
