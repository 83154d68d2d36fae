"""``python -m torchlight.cli``: the ``torchlight`` command."""
from torchlight.cli import run

if __name__ == "__main__":
    run()
