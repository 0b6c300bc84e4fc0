"""``python -m rfppo.train``: rfppo-train."""

import sys

from rfppo.train.cli import main

sys.exit(main())
