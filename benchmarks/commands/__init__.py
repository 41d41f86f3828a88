"""The harness's commands (`python -m benchmarks <command>`, `bh-validate <command>`), one
module each: `HELP` (one line), `arguments(parser)` (the command's own arguments) and
`run(args) -> int`. A command module imports nothing heavy at import (the parser is built
before XLA's CPU device count is set, `benchmarks.harness._args.cpu_devices`); `run` imports what
the command runs. A new command is a module here and its name in `COMMANDS`."""

# command -> its module in this package, in the order `--help` lists them
COMMANDS = (
    "scenes",
    "render",
    "compare",
    "sweep",
    "horizon",
    "geodesics",
    "cone",
    "drift",
    "shift",
    "antialias",
    "timing",
    "regress",
    "conformance",
    "export",
    "score",
    "ring",
)
