"""MkDocs hook: pages whose text comes from the code, so that they cannot drift from it.

- ``<!-- cli-reference -->`` becomes the reference of every ``torchlight`` command, read from the
  argparse parser the command itself uses (``torchlight.cli.parser.build_parser``).
- ``<!-- layers -->`` becomes the table of the package's layers, read from ``LAYERS`` in
  ``tests/test_layout.py``, the test that checks every import against them.
- ``<!-- changelog -->`` becomes the repository's ``CHANGELOG.md``.
"""
from __future__ import annotations

import argparse
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if ROOT not in sys.path:  # the checkout's package, installed or not
    sys.path.insert(0, ROOT)


def _default(action: argparse.Action) -> str:
    if action.default in (None, argparse.SUPPRESS) or isinstance(action, argparse._StoreTrueAction):
        return ""
    if isinstance(action.default, (list, tuple)) and not action.default:
        return ""
    return f"`{action.default}`"


def _cell(text: str) -> str:
    return " ".join((text or "").split()).replace("|", "\\|")


def cli_reference() -> str:
    """Markdown for every subcommand: its one-line help, its usage and a table of its options."""
    from torchlight.cli.parser import build_parser

    parser = build_parser()
    parser.prog = "torchlight"
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {choice.dest: choice.help for choice in commands._choices_actions}
    out = []
    for name, sub in commands.choices.items():
        sub.prog = f"torchlight {name}"
        out += [f"## `torchlight {name}`", "", _cell(helps.get(name, "")), "", "```text",
                sub.format_usage().strip(), "```", "",
                "| argument | default | meaning |", "|---|---|---|"]
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            names = ", ".join(action.option_strings) or action.dest
            if action.metavar and action.option_strings:
                names += f" {action.metavar}"
            elif action.choices and action.option_strings:
                names += " {" + ",".join(map(str, action.choices)) + "}"
            out.append(f"| `{names}` | {_default(action)} | {_cell(action.help)} |")
        out.append("")
    return "\n".join(out)


def layers() -> str:
    """Markdown: the layers, lowest first, with what each holds and its modules."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("test_layout", os.path.join(ROOT, "tests", "test_layout.py"))
    layout = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(layout)
    out = ["| layer | what it holds | modules (`torchlight.`) |", "|---|---|---|"]
    for name, (holds, modules) in layout.LAYERS.items():
        listed = ", ".join(f"`{m}`" if m else "the package" for m in modules)
        out.append(f"| {name} | {_cell(holds)} | {listed} |")
    return "\n".join(out)


def on_page_markdown(markdown: str, page, config, files) -> str:
    if "<!-- cli-reference -->" in markdown:
        markdown = markdown.replace("<!-- cli-reference -->", cli_reference())
    if "<!-- layers -->" in markdown:
        markdown = markdown.replace("<!-- layers -->", layers())
    if "<!-- changelog -->" in markdown:
        with open(os.path.join(ROOT, "CHANGELOG.md"), encoding="utf-8") as f:
            text = f.read()
        markdown = markdown.replace("<!-- changelog -->", text.split("\n", 1)[1])  # its own title is the page's
    return markdown
