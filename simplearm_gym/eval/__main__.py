"""``python -m simplearm_gym.eval``: the same as ``simplearm eval``."""

import sys

from .cli import main

sys.exit(main())
