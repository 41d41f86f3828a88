"""`python -m reports`: see reports/_build.py."""

import sys

from ._build import main

if __name__ == "__main__":
    sys.exit(main())
