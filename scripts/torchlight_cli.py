#!/usr/bin/env python
"""The ``torchlight`` command as a script: ``python scripts/torchlight_cli.py simulate ...``."""
from torchlight.cli import run

if __name__ == "__main__":
    run()
