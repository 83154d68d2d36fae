"""Shared by the benchmark scripts: write a report as JSON and say where."""
import json
import os


def write_json(report, path: str) -> None:
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    with open(path, "w") as f:
        json.dump(report, f, indent=2)
    print(f"wrote {path}")
