"""One ``torchlight`` command: its arguments parsed, its output folder checked, its work run, bad input
told in one line (exit status 2)."""
from __future__ import annotations

import os
import sys

from torchlight.cli.outputs import check_out
from torchlight.cli.parser import build_parser
from torchlight.errors import TorchlightError
from torchlight.threads import fit_threads_to_load


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    if args.command != "studio":  # a server lives longer than the load it starts beside
        fit_threads_to_load()
    try:
        if getattr(args, "out", None):  # before any work: minutes of it must not end at a folder
            check_out(args.out)
        args.func(args)
    except TorchlightError as error:
        print(f"torchlight: error: {error}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into `head` and the like: the outputs are written, stop quietly
        sys.stdout = open(os.devnull, "w")
    return 0
