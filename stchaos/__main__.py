"""``python -m stchaos``."""

import sys

from .cli import main

sys.exit(main())
