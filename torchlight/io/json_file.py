"""JSON files as other tools read them: strict JSON (RFC 8259), which has no NaN or Infinity.

Python's ``json`` writes ``NaN`` for a missing value (a region painted with bounds but no level, an
error not computed), which browsers' ``JSON.parse``, jq and most other parsers refuse: such values are
written as ``null`` instead, as the studio sends them.
"""
from __future__ import annotations

import json
import math


def json_safe(value):
    """``value`` with every non-finite float as None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def write_json(path: str, value) -> None:
    """Writes ``value`` (dicts, lists, numbers, strings) to ``path`` as strict JSON, indented."""
    with open(path, "w", encoding="utf-8") as f:
        json.dump(json_safe(value), f, indent=2, allow_nan=False)
        f.write("\n")
