"""``python -m stchaos``."""

import sys

from stchaos.cli import main

sys.exit(main())
