"""``python -m cosim.validation`` is ``python -m cosim.validation.highway``."""

from cosim.validation.highway import main

raise SystemExit(main())
