"""``python -m mavsim.scenario [--write PATH]``: print or write docs/scenarios.md."""

from mavsim.scenario.docs import main

if __name__ == "__main__":
    raise SystemExit(main())
