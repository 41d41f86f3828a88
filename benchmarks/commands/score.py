"""`score FOLDER --name NAME`: the answers written into an exported folder, scored against the
reference (the file route)."""

HELP = "score the answers written into an exported folder"


def arguments(p):
    p.add_argument("folder", help="a folder written by export, with the renderer's answers")
    p.add_argument("--name", required=True, help="the renderer's name (names results)")
    p.add_argument("--version", default="files", help="the renderer's version")
    p.add_argument("--out", default="reports/out/score", help="output folder")
    p.add_argument("--band", type=int, default=2, help="edge band width, pixels")
    p.add_argument("--no-progress", dest="progress", action="store_false")


def run(args) -> int:
    from ._file_route import run_score

    return run_score(args)
