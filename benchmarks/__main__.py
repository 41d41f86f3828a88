"""`python -m benchmarks <command>`: the harness CLI (see benchmarks/_cli.py, README)."""

import sys

from ._cli import main

if __name__ == "__main__":
    sys.exit(main())
