"""Built-in paint specs (``builtin:NAME`` wherever a target is asked for): what a designer would paint
on the built-in scenes, used by ``torchlight demo``, the benchmark ``scripts/bench_intent.py`` and the
tests. Each names its scene and, where pendants are wanted, the mid-air stack to offer them."""
from __future__ import annotations

import copy

from torchlight.errors import TorchlightError

SPECS: dict[str, dict] = {
    "office": {
        "scene": "office",
        "description": "desk tops 500 lx, the whole floor 300 lx, walls and ceiling unpainted",
        "rules": [
            {"name": "floor", "select": {"part": "floor"}, "level": 300},
            {"name": "desks", "select": {"part": "desk top"}, "level": 500},
        ],
    },
    "office-requirements": {
        "scene": "office",
        "description": "EN 12464-1 for an office: desks Em >= 500 lx and U0 >= 0.6, the floor 300 lx and 0.4, walls "
                       "75 lx and 0.1, the ceiling 50 lx and 0.1",
        "rules": [
            {"name": "floor", "select": {"part": "floor"}, "mean_min": 300, "uniformity": 0.4},
            {"name": "desks", "select": {"part": "desk top"}, "mean_min": 500, "uniformity": 0.6},
            {"name": "walls", "select": {"part": "walls"}, "mean_min": 75, "uniformity": 0.1},
            {"name": "ceiling", "select": {"part": "ceiling"}, "mean_min": 50, "uniformity": 0.1},
        ],
    },
    "gallery": {
        "scene": "gallery",
        "description": "the walls washed at 200 lx between 0.8 and 2.4 m (where art hangs), the floor at most 150 lx",
        "rules": [
            {"name": "floor", "select": {"part": "floor"}, "max": 150},
            {"name": "walls", "select": {"part": "walls", "height": [0.8, 2.4]}, "level": 200},
        ],
    },
    "dining": {
        "scene": "dining",
        "midair": "2.0:3.0:0.1",
        "description": "the table top 400 lx under pendants of unknown height, the floor 50-200 lx",
        "rules": [
            {"name": "floor", "select": {"part": "floor"}, "range": [50, 200]},
            {"name": "table", "select": {"part": "table top"}, "level": 400},
        ],
    },
    "accent": {
        "scene": "room",
        "description": "a 2 x 1 m accent of 300 lx on one wall, the rest of that wall at most 100 lx, the floor 100 lx",
        "rules": [
            {"name": "floor", "select": {"part": "floor"}, "level": 100},
            {"name": "back wall", "select": {"part": "walls", "box": [[0, 3.95, 0], [6, 4, 3]]}, "max": 100},
            {"name": "accent", "select": {"box": [[2, 3.95, 1], [4, 4, 2]]}, "level": 300},
        ],
    },
    "corridor": {
        "scene": "corridor",
        "description": "the floor 150 lx along the whole corridor, the walls at least 50 lx up to 2 m",
        "rules": [
            {"name": "walls", "select": {"part": "walls", "height": [0, 2.0]}, "min": 50},
            {"name": "floor", "select": {"part": "floor"}, "level": 150},
        ],
    },
    "contradictory": {
        "scene": "room",
        "description": "a bright floor (400 lx) beside a dark wall (at most 30 lx): no light meets both",
        "rules": [
            {"name": "floor", "select": {"part": "floor"}, "level": 400},
            {"name": "dark wall", "select": {"part": "walls", "box": [[5.95, 0, 0], [6, 4, 3]]}, "max": 30},
        ],
    },
    "teaser": {
        "scene": "teaser",
        "description": "the paper-scale building painted by zones: offices 500 lx, meeting rooms 300 lx, the corridor 100 lx",
        "rules": [
            {"name": "corridor", "select": {"part": "floor", "box": [[0, 5, -0.1], [18, 7, 0.1]]}, "level": 100},
            *({"name": f"{kind} {i + 1}{'ab'[j]}", "select": {"part": "floor", "box": [[6 * i, 7 * j, -0.1],
                                                                                       [6 * i + 6, 7 * j + 5, 0.1]]},
               "level": level}
              for j in range(2) for i, (kind, level) in enumerate([("office", 500), ("meeting room", 300), ("office", 500)])),
        ],
    },
}


def builtin_spec(name: str) -> dict:
    """A copy of the built-in paint spec ``name`` (without its ``scene`` and ``midair`` keys)."""
    if name not in SPECS:
        raise TorchlightError(f"unknown built-in paint spec {name!r}; choose one of {', '.join(SPECS)}")
    spec = copy.deepcopy(SPECS[name])
    for key in ("scene", "midair"):
        spec.pop(key, None)
    return spec
