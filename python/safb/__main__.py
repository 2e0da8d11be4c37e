"""``python -m safb``: the same as the ``safb`` command."""

from safb.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
