"""lights.json: round trip and validation."""
import json

import pytest
import torch

from torchlight.errors import TorchlightError
from torchlight.forward.lights import Lights


def test_round_trip_with_optional_fields(tmp_path):
    lights = Lights.create([[1, 2, 3], [4, 5, 6]], [[0, 0, -2], [1, 0, 0]], [100, 50], 0.25,
                           votes=torch.tensor([12.5, 3.0]), plane=torch.tensor([3, 7]), midair=torch.tensor([False, True]))
    path = tmp_path / "lights.json"
    lights.to_json(str(path))
    back = Lights.from_json(str(path))
    assert torch.allclose(back.position, lights.position) and torch.allclose(back.normal, lights.normal)
    assert back.normal[0].tolist() == [0, 0, -1]  # normalised on creation
    assert back.power.tolist() == [100, 50] and back.size.tolist() == [0.25, 0.25]
    assert back.votes.tolist() == [12.5, 3.0] and back.plane.tolist() == [3, 7] and back.midair.tolist() == [False, True]


def test_size_defaults(tmp_path):
    path = tmp_path / "l.json"
    path.write_text(json.dumps({"lights": [{"position": [0, 0, 3], "normal": [0, 0, -1], "power": 10}]}))
    assert Lights.from_json(str(path)).size.tolist() == pytest.approx([0.2])
    assert Lights.from_json(str(path), default_size=0.5).size.tolist() == [0.5]


@pytest.mark.parametrize("data, message", [
    ("{", r"not valid JSON"),
    ('{"light": []}', r'expected an object \{"lights": \[...\]\}'),
    ('{"lights": [{"normal": [0, 0, -1], "power": 1}]}', r"lights\[0\]\.position is missing; expected \[x, y, z\]"),
    ('{"lights": [{"position": [0, 0], "normal": [0, 0, -1], "power": 1}]}', r"lights\[0\]\.position = \[0, 0\]; expected a list of 3 finite numbers"),
    ('{"lights": [{"position": [0, 0, 1], "normal": [0, 0, 0], "power": 1}]}', r"lights\[0\]\.normal is zero"),
    ('{"lights": [{"position": [0, 0, 1], "normal": [0, 0, -1], "power": -5}]}', r"lights\[0\]\.power = -5; expected a positive number"),
    ('{"lights": [{"position": [0, 0, 1], "normal": [0, 0, -1], "power": "100"}]}', r"lights\[0\]\.power = '100'; expected a positive number"),
    ('{"lights": [{"position": [0, 0, 1], "normal": [0, 0, -1]}]}', r"lights\[0\]\.power is missing"),
    ('{"lights": [{"position": [0, 0, 1], "normal": [0, 0, -1], "power": 1, "size": -1}]}', r"lights\[0\]\.size = -1; expected a number >= 0"),
    ('{"lights": [{"position": [0, 0, 1], "normal": [0, 0, -1], "power": 1, "plane": 1.5}]}', r"lights\[0\]\.plane = 1.5; expected an integer"),
    ('{"lights": [1]}', r"lights\[0\] is int; expected an object"),
])
def test_bad_lights_files(tmp_path, data, message):
    path = tmp_path / "bad.json"
    path.write_text(data)
    with pytest.raises(TorchlightError, match=message) as info:
        Lights.from_json(str(path))
    assert str(path) in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(TorchlightError, match="lights file not found"):
        Lights.from_json(str(tmp_path / "nope.json"))
