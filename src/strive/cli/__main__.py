"""``python -m strive.cli``."""

from strive.cli import main

raise SystemExit(main())
