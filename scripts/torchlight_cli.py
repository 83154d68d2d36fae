#!/usr/bin/env python
"""The ``torchlight`` command as a script: ``python scripts/torchlight_cli.py simulate ...``."""
import sys

from torchlight.cli import main

if __name__ == "__main__":
    sys.exit(main())
