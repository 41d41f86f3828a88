"""`python -m benchmarks`: the harness CLI is issue 4; for now it runs the reference benchmark."""

import sys

from .bench_reference import main

if __name__ == "__main__":
    sys.exit(main())
