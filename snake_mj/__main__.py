"""``python -m snake_mj`` = ``snake-mj``."""

import sys

from snake_mj.cli import main

sys.exit(main())
