"""``python -m synth``."""

from .cli import main

raise SystemExit(main())
