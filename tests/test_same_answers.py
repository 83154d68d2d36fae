"""scripts/same_answers.py: two benchmark files are the same answers when every value but the times is
equal, and a difference is named by its path."""
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(ROOT, "scripts", "same_answers.py")


def run(*args):
    return subprocess.run([sys.executable, SCRIPT, *map(str, args)], capture_output=True, text=True, timeout=60)


def test_times_aside_the_answers_are_compared_value_by_value(tmp_path):
    before = {"date": "2026-12-24", "cases": [{"error": 0.25, "lights": [1.0, 2.0], "seconds": 3.0, "faster": True}]}
    later = json.loads(json.dumps(before))
    later["date"], later["cases"][0]["seconds"], later["cases"][0]["faster"] = "2026-12-25", 9.0, False
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps(before))
    b.write_text(json.dumps(later))
    same = run(a, b)
    assert same.returncode == 0 and "3 values equal" in same.stdout, same.stdout
    later["cases"][0]["lights"][1] = 2.0000001
    b.write_text(json.dumps(later))
    moved = run(a, b)
    assert moved.returncode == 1 and ".cases[0].lights[1]: 2.0 before, 2.0000001 after" in moved.stdout, moved.stdout
    assert run(a, tmp_path / "missing.json").returncode == 2
