"""The one exception torchlight raises for bad input."""


class TorchlightError(ValueError):
    """Bad input caught at the API boundary.

    The message names what was wrong (the file, the field, the value) and what was expected; the CLI
    prints it without a traceback and exits non-zero.
    """
