"""``python -m torchlight``: the command-line tool (:mod:`torchlight.cli`)."""
from torchlight.cli import run

run()
