"""Console entry point for `offboard`; the process itself lands with its own issue."""
import sys


def main(argv=None) -> int:
    print("offboard: not yet implemented (see the project's open issues)", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
