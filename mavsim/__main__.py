"""``python -m mavsim``: the same entry point as the ``mavsim`` command."""

from mavsim.cli import main

raise SystemExit(main())
