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


def test_a_mix_of_products_is_its_parts(tmp_path):
    """A catalogue's mixed set (two luminaires, ``kind`` per light) gives, light by light, what each
    product's own set gives: direct light with shadows, the share of flux no surface receives, glare
    terms; written and read back, each light keeps its own file."""
    import math

    from tests.photometry_files import ies_text
    from torchlight.examples import scenes
    from torchlight.forward.direct import irradiance
    from torchlight.forward.escape import escaped_share
    from torchlight.forward.glare import glare_terms
    from torchlight.forward.luminaire import Luminaire
    from torchlight.scene import Scene

    files = []
    for name, exponent in (("narrow.ies", 6.0), ("wide.ies", 1.0)):
        files.append(tmp_path / name)
        files[-1].write_text(ies_text(exponent=exponent, lumens=2000.0, peak=2000.0 * (exponent + 1) / (2 * math.pi),
                                      opening=(0.3, 0.3, 0.0)))
    narrow, wide = (Luminaire.from_file(str(f)) for f in files)
    a = Lights.create([[1.0, 1.0, 2.99], [4.0, 3.0, 2.99]], [0, 0, -1.0], [2000.0, 1500.0], luminaire=narrow)
    b = Lights.create([[3.0, 1.5, 2.99]], [1.0, 0, 0], [1800.0], luminaire=wide)
    mixed = Lights.mixture([a.subset(torch.tensor([0])), b, a.subset(torch.tensor([1]))])
    assert mixed.mixed and mixed.kind.tolist() == [0, 1, 0] and len(mixed.kinds()) == 2
    order = [0, 2, 1]  # where a's lights and b's light sit in the mixture
    scene = Scene.from_mesh(scenes.room().mesh)
    rc, points, normals = scene.texel_points()
    apart = torch.cat([irradiance(points, normals, s, scene=scene, per_light=True, progress=False) for s in (a, b)], 1)
    together = irradiance(points, normals, mixed, scene=scene, per_light=True, progress=False)
    assert torch.equal(together[:, order], apart)
    share = torch.cat([escaped_share(scene, s) for s in (a, b)])
    assert torch.equal(escaped_share(scene, mixed)[order], share)
    eye, view = torch.tensor([5.5, 2.0, 1.2]), torch.tensor([-1.0, 0.0, 0.0])
    terms = torch.cat([glare_terms(eye, view, s, scene) for s in (a, b)])
    assert torch.allclose(glare_terms(eye, view, mixed, scene)[order], terms, rtol=1e-12)
    mixed.to_json(str(tmp_path / "lights.json"))
    back = Lights.from_json(str(tmp_path / "lights.json"))
    assert back.kind.tolist() == [0, 1, 0] and [back.luminaire_of(k).name for k in range(3)] == \
        [str(files[0]), str(files[1]), str(files[0])]
    assert torch.equal(irradiance(points, normals, back, scene=scene, progress=False),
                       irradiance(points, normals, mixed, scene=scene, progress=False))
    with pytest.raises(TorchlightError, match="some lights but not all"):
        data = json.loads((tmp_path / "lights.json").read_text())
        del data["lights"][1]["luminaire"]
        Lights.from_dict(data, "x.json", read_files=True)
