"""``python -m torchlight``: the command-line tool (:mod:`torchlight.cli`)."""
import sys

from torchlight.cli import main

sys.exit(main())
