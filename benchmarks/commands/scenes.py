"""`scenes`: the scene catalogue, one line per scene (name, frames, description)."""

HELP = "list the scene catalogue"


def arguments(p):
    """`scenes` takes no arguments."""


def run(args) -> int:
    """The catalogue, each scene with its frames and description."""
    from ..harness._catalogue import load, names

    for n in names():
        e = load(n)
        over = e.field if isinstance(e.field, str) else " and ".join(e.field or ())
        seq = f" ({len(e.frames)} frames over {over})" if e.is_sequence else ""
        print(f"{n:22s}{seq}\n    {e.description}")
    return 0
