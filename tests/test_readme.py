"""The README's Python examples run as written."""
import os
import re

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_readme_python_examples_run(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the examples write their pictures into the working directory
    text = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "torch.Size([5, 3])" in out and "too large" in out
    assert (tmp_path / "diagnosis.png").exists()


def test_paper_figures_script_writes_every_figure(tmp_path):
    # The README links the PNGs this script writes (scripts/figures/paper_fig*.png).
    import subprocess
    import sys

    result = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "paper_figures.py"), "--out", str(tmp_path)],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["paper_fig2_contours.png", "paper_fig3_ellipses.png", "paper_fig4_intensity.png",
                     "paper_fig5_stack.png"]
    assert all((tmp_path / n).stat().st_size > 10_000 for n in names)
    assert "100 W fine; 25 W too small; 400 W too large; 1600 W too large" in result.stdout
    text = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
    assert all(f"scripts/figures/{n}" in text for n in names)
