"""``python -m hydrosph.workflows`` is the ``hydrosph`` command."""

from .cli import main

raise SystemExit(main())
