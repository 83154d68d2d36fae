"""The README's and the docs' examples work as written: every Python block runs, every `torchlight`
command line in a shell block parses with the CLI's own parser, every key of a paint spec is in the
paint-spec reference, and the docs site builds with `mkdocs build --strict`."""
import glob
import os
import re
import shlex
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PAGES = [os.path.join(ROOT, "README.md")] + sorted(glob.glob(os.path.join(ROOT, "docs", "**", "*.md"), recursive=True))


def read(path: str) -> str:
    with open(path, encoding="utf-8") as f:
        return f.read()


def blocks(text: str, language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", text, flags=re.S)


def test_python_examples_run(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the examples write their pictures into the working directory
    ran = 0
    for page in PAGES:
        for block in blocks(read(page), "python"):
            exec(compile(block, os.path.relpath(page, ROOT), "exec"), {})
            ran += 1
    assert ran >= 5
    out = capsys.readouterr().out
    assert "torch.Size([5, 3])" in out and "too large" in out
    assert (tmp_path / "diagnosis.png").exists()


def command_lines(text: str):
    """`torchlight ...` lines of shell blocks and of indented (4-space) command blocks, comments cut."""
    shell = blocks(text, "bash") + blocks(text, "sh")
    indented = re.findall(r"(?m)^    (torchlight .*)$", text)
    for line in [l for b in shell for l in b.splitlines()] + indented:
        line = line.split(" #")[0].strip()
        for part in re.split(r"&&|;", line):
            part = part.strip()
            if part.startswith("torchlight ") and "[" not in part and "..." not in part:
                yield part


def test_every_command_line_parses():
    from torchlight.cli.parser import build_parser

    parser, checked = build_parser(), 0
    for page in PAGES:
        for line in command_lines(read(page)):
            try:
                parser.parse_args(shlex.split(line)[1:])
            except SystemExit:
                pytest.fail(f"{os.path.relpath(page, ROOT)}: {line!r} does not parse")
            checked += 1
    assert checked >= 20


def test_every_paint_spec_key_is_in_the_reference():
    from torchlight.intent.paint import PAINTS, RULE_KEYS, SELECTORS

    reference = read(os.path.join(ROOT, "docs", "guide", "paint-spec.md")).split("## Every key of a paint spec")[1]
    keys = set(RULE_KEYS) | set(SELECTORS) | set(PAINTS) | {"rules", "units", "description", "observers", "ugr_max"}
    missing = sorted(k for k in keys - {"select"} if f"| `{k}` |" not in reference)
    assert not missing, f"not in docs/guide/paint-spec.md's key tables: {missing}"


def test_docs_site_builds_strict(tmp_path):
    result = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(tmp_path / "site")],
                            cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    cli = read(str(tmp_path / "site" / "guide" / "cli" / "index.html"))
    assert "torchlight locate" in cli and "--max-lights" in cli and "<!-- cli-reference -->" not in cli


def test_paper_figures_script_writes_every_figure(tmp_path):
    # The docs link the PNGs this script writes (docs/figures/paper_fig*.png).
    result = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "paper_figures.py"), "--out", str(tmp_path)],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["paper_fig2_contours.png", "paper_fig3_ellipses.png", "paper_fig4_intensity.png",
                     "paper_fig5_stack.png"]
    assert all((tmp_path / n).stat().st_size > 10_000 for n in names)
    assert "100 W fine; 25 W too small; 400 W too large; 1600 W too large" in result.stdout
    text = read(os.path.join(ROOT, "docs", "benchmarks", "paper-figures.md"))
    assert all(f"../figures/{n}" in text for n in names)
