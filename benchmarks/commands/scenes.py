"""`scenes`: the scene catalogue, one line per scene (name, frames, description)."""

HELP = "list the scene catalogue"


def arguments(p):
    """`scenes` takes no arguments."""


def run(args) -> int:
    from ..harness._catalogue import run as scenes

    return scenes(args)
