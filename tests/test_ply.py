"""The PLY read without trimesh (torchlight.scene.ply) gives what trimesh's reading gives, field by field,
for every kind it takes, and hands the others to trimesh; the CLI's locate on a PLY never imports trimesh."""
import subprocess
import sys

import numpy as np
import pytest
import trimesh

from torchlight.scene import mesh as mesh_module
from torchlight.examples import scenes
from torchlight.scene.mesh import load_mesh, write_ply
from torchlight.scene.ply import read_simple_ply

TYPES = {"f4": "float", "f8": "double", "u1": "uchar", "i4": "int", "u4": "uint", "i2": "short"}


def write(path, fmt, vertices, faces, vprops=(), fprops=(), list_types=("uchar", "int"), vertex_types=("f4",) * 3):
    """A PLY written by hand: ``vprops`` and ``fprops`` are ``(name, numpy type, values)``; ``faces`` a list
    of index lists (polygons allowed)."""
    vfields = [(c, t, vertices[:, k]) for k, (c, t) in enumerate(zip("xyz", vertex_types))] + list(vprops)
    header = [f"ply", f"format {fmt} 1.0", "comment by hand", f"element vertex {len(vertices)}"]
    header += [f"property {TYPES[t]} {name}" for name, t, _ in vfields]
    header += [f"element face {len(faces)}", f"property list {list_types[0]} {list_types[1]} vertex_indices"]
    header += [f"property {TYPES[t]} {name}" for name, t, _ in fprops]
    header.append("end_header")
    with open(path, "wb") as f:
        f.write(("\n".join(header) + "\n").encode())
        if fmt == "ascii":
            for k in range(len(vertices)):
                f.write((" ".join(repr(float(v[k])) if t[0] == "f" else str(int(v[k])) for _, t, v in vfields) + "\n").encode())
            for k, face in enumerate(faces):
                cells = [str(len(face))] + [str(i) for i in face] + [repr(float(v[k])) if t[0] == "f" else str(int(v[k]))
                                                                     for _, t, v in fprops]
                f.write((" ".join(cells) + "\n").encode())
        else:
            order = "<" if fmt == "binary_little_endian" else ">"
            code = {"uchar": "u1", "int": "i4", "uint": "u4", "short": "i2"}
            for k in range(len(vertices)):
                for _, t, v in vfields:
                    f.write(np.array(v[k], dtype=order + t).tobytes())
            for k, face in enumerate(faces):
                f.write(np.array(len(face), dtype=order + code[list_types[0]]).tobytes())
                f.write(np.array(face, dtype=order + code[list_types[1]]).tobytes())
                for _, t, v in fprops:
                    f.write(np.array(v[k], dtype=order + t).tobytes())


def box(seed):
    g = np.random.default_rng(seed)
    built = trimesh.creation.box((2.0, 3.0, 1.5))
    vertices = built.vertices + g.normal(0, 0.01, built.vertices.shape)
    return vertices, built.faces.tolist(), g


def both_readers(path, monkeypatch):
    fast = load_mesh(str(path))
    with monkeypatch.context() as m:
        m.setattr(mesh_module, "read_simple_ply", lambda name: None)
        slow = load_mesh(str(path))
    return fast, slow


def assert_same(fast, slow):
    np.testing.assert_array_equal(fast.vertices, slow.vertices)
    np.testing.assert_array_equal(fast.faces, slow.faces)
    np.testing.assert_array_equal(fast.face_index, slow.face_index)
    np.testing.assert_array_equal(fast.input_faces, slow.input_faces)
    assert sorted(fast.vertex_properties) == sorted(slow.vertex_properties)
    for name in slow.vertex_properties:
        np.testing.assert_array_equal(fast.vertex_properties[name], slow.vertex_properties[name], err_msg=name)
    assert sorted(fast.face_properties) == sorted(slow.face_properties)
    for name in slow.face_properties:
        np.testing.assert_array_equal(fast.face_properties[name], slow.face_properties[name], err_msg=name)


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian", "binary_big_endian"])
@pytest.mark.parametrize("seed", range(2))
def test_simple_ply_reads_as_trimesh_reads_it(tmp_path, monkeypatch, fmt, seed):
    vertices, faces, g = box(seed)
    V, F = len(vertices), len(faces)
    vprops = [("irradiance", "f4", g.uniform(0, 500, V)), ("red", "u1", g.integers(0, 256, V)),
              ("green", "u1", g.integers(0, 256, V)), ("blue", "u1", g.integers(0, 256, V)),
              ("alpha", "u1", g.choice([0, 255], V))]
    fprops = [("room", "i4", g.integers(0, 3, F)), ("weight", "f8", g.uniform(0, 1, F))]
    path = tmp_path / "painted.ply"
    write(path, fmt, vertices, faces, vprops, fprops, vertex_types=("f8", "f8", "f8") if seed else ("f4",) * 3)
    assert read_simple_ply(str(path)) is not None  # the fast path is taken
    fast, slow = both_readers(path, monkeypatch)
    assert_same(fast, slow)
    assert {"rgb", "alpha", "irradiance", "red"} <= set(fast.vertex_properties)
    assert set(fast.face_properties) == {"room", "weight"}


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian"])
def test_colours_without_alpha_and_no_properties(tmp_path, monkeypatch, fmt):
    vertices, faces, g = box(3)
    V = len(vertices)
    for vprops in ([], [(c, "u1", g.integers(0, 256, V)) for c in ("red", "green", "blue")]):
        path = tmp_path / f"plain{len(vprops)}.ply"
        write(path, fmt, vertices, faces, vprops, list_types=("uchar", "uint"))
        assert read_simple_ply(str(path)) is not None
        assert_same(*both_readers(path, monkeypatch))


def test_what_the_fast_path_does_not_take_goes_to_trimesh(tmp_path, monkeypatch):
    vertices, faces, g = box(4)
    V = len(vertices)
    quads = [[0, 1, 3, 2]] + faces[2:]  # a polygon among the triangles
    cases = {
        "polygon": dict(faces=quads, fmt="ascii"),  # trimesh reads mixed polygons from ASCII only
        "float colours": dict(vprops=[(c, "f4", g.uniform(0, 1, V)) for c in ("red", "green", "blue")]),
        "texture": dict(vprops=[("u", "f4", g.uniform(0, 1, V)), ("v", "f4", g.uniform(0, 1, V))]),
        "face colours": dict(fprops=[(c, "u1", g.integers(0, 256, len(faces))) for c in ("red", "green", "blue")]),
    }
    for name, case in cases.items():
        path = tmp_path / f"{name.replace(' ', '_')}.ply"
        write(path, case.get("fmt", "binary_little_endian"), vertices, case.get("faces", faces), case.get("vprops", ()),
              case.get("fprops", ()))
        assert read_simple_ply(str(path)) is None, name
        load_mesh(str(path))  # trimesh reads it


def test_written_results_and_built_in_scenes_read_the_same(tmp_path, monkeypatch):
    built = scenes.get("teaser").mesh
    built.export(tmp_path / "teaser.ply")  # trimesh's own writer
    assert_same(*both_readers(tmp_path / "teaser.ply", monkeypatch))
    vertices, faces, g = box(5)
    write_ply(str(tmp_path / "result.ply"), vertices, np.asarray(faces), {"irradiance": g.uniform(0, 9, len(vertices))},
              {"plane": np.arange(len(faces), dtype=float)})
    assert read_simple_ply(str(tmp_path / "result.ply")) is not None
    assert_same(*both_readers(tmp_path / "result.ply", monkeypatch))


@pytest.mark.parametrize("damage", ["truncated", "negative count", "text in binary"])
def test_a_broken_ply_is_one_clear_error_not_garbage(tmp_path, damage):
    from torchlight.errors import TorchlightError

    vertices, faces, _ = box(6)
    path = tmp_path / "broken.ply"
    write(path, "binary_little_endian", vertices, faces)
    data = path.read_bytes()
    if damage == "truncated":
        data = data[:-20]
    elif damage == "negative count":
        data = data.replace(b"element vertex 8", b"element vertex -8")
    else:
        data = data.replace(b"end_header\n", b"end_header\n1 2 3\n")[:-40]
    path.write_bytes(data)
    assert read_simple_ply(str(path)) is None
    with pytest.raises(TorchlightError, match="broken.ply"):
        load_mesh(str(path))


def test_locate_on_a_ply_does_not_import_trimesh(tmp_path):
    from torchlight.intent.samples import write_samples_csv
    from torchlight.scene import Scene

    built = scenes.get("office")
    built.mesh.export(tmp_path / "office.ply")
    scene = Scene.from_mesh(built.mesh)
    _, centre, normal = scene.texel_points()
    centre, normal = centre[::7], normal[::7]
    level = np.full(len(centre), 200.0)  # a level everywhere: some lights will do
    write_samples_csv(str(tmp_path / "grid.csv"), centre.numpy(), normal.numpy(), level)
    code = ("import sys; from torchlight.cli import main; "
            f"sys.argv = ['torchlight', 'locate', {str(tmp_path / 'office.ply')!r}, '--target', "
            f"{str(tmp_path / 'grid.csv')!r}, '--out', {str(tmp_path / 'out')!r}, '--power', '100', '--quiet']\n"
            "try:\n    main()\nexcept SystemExit as e:\n    assert not e.code, e.code\n"
            "print('imported trimesh' if 'trimesh' in sys.modules else 'no trimesh')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().splitlines()[-1] == "no trimesh"
    assert (tmp_path / "out" / "lights.json").exists()
