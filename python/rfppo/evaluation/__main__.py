"""``python -m rfppo.evaluation``: rfppo-eval."""

import sys

from rfppo.evaluation.cli import main

sys.exit(main())
