"""``python -m cli``: the same as the ``softroom`` script (the tools start servers with it)."""

import sys

from .main import main

sys.exit(main())
