"""``python -m safb``: the same as the ``safb`` command."""

from safb.cli import main

raise SystemExit(main())
