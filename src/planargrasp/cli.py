"""The ``planargrasp`` command line."""

import sys


def main(argv=None):
    """Run the command line; return the exit code."""
    return 0


if __name__ == "__main__":
    sys.exit(main())
