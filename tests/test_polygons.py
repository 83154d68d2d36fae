"""A mesh file's polygons as triangles: every triangle inside the polygon, wound as it is, the polygon's
area exactly (shoelace), for polygons that are not convex; and an OBJ room whose L-shaped ceiling and
floor are one hexagon each gets one ceiling plane of the L's area and a design with no light outside it."""
import json

import numpy as np
import pytest

from torchlight.cli import main
from torchlight.scene import Scene
from torchlight.scene.polygons import triangulate

L_SHAPE = [(0, 0), (8, 0), (8, 4), (4, 4), (4, 8), (0, 8)]  # 48 m², the corner x, y > 4 left out
SHAPES = {
    "L": L_SHAPE,
    "U": [(0, 0), (6, 0), (6, 5), (4, 5), (4, 2), (2, 2), (2, 5), (0, 5)],
    "comb": [(0, 0), (9, 0), (9, 3), (8, 3), (7, 1), (6, 3), (5, 1), (4, 3), (3, 1), (2, 3), (1, 1), (0, 3)],
    "square with a point on an edge": [(0, 0), (2, 0), (4, 0), (4, 4), (0, 4)],
}


def inside(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Even-odd rule: which ``points [M, 2]`` lie inside ``polygon [N, 2]``."""
    x, y = points[:, 0, None], points[:, 1, None]
    a, b = polygon, np.roll(polygon, -1, axis=0)
    crosses = ((a[:, 1] > y) != (b[:, 1] > y)) & (x < a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1] + 1e-300))
    return crosses.sum(1) % 2 == 1


@pytest.mark.parametrize("name", list(SHAPES))
@pytest.mark.parametrize("turned", [False, True])
def test_triangles_lie_inside_the_polygon_and_sum_to_its_area(name, turned):
    flat = np.asarray(SHAPES[name], dtype=float)
    if turned:  # the other winding, on a tilted plane in 3D
        flat = flat[::-1].copy()
    lift = np.array([[1.0, 0.0, 0.0], [0.0, 0.8, 0.6]])  # an orthonormal pair: lengths and areas kept
    points = flat @ lift + np.array([1.0, 2.0, 3.0])
    triangles = triangulate(points)
    assert len(triangles) == len(flat) - 2
    shoelace = 0.5 * float(np.sum(flat[:, 0] * np.roll(flat[:, 1], -1) - np.roll(flat[:, 0], -1) * flat[:, 1]))
    normal = np.cross(lift[0], lift[1]) * np.sign(shoelace)
    area = 0.0
    for a, b, c in triangles:
        cross = np.cross(points[b] - points[a], points[c] - points[a])
        assert cross @ normal >= -1e-12, (name, a, b, c)  # wound as the polygon
        area += 0.5 * float(cross @ normal)
        centroid = (flat[a] + flat[b] + flat[c]) / 3
        if cross @ normal > 1e-12:
            assert inside(flat, centroid[None])[0], (name, a, b, c)
    assert area == pytest.approx(abs(shoelace), rel=1e-12)


def l_room(folder) -> str:
    """An 8 × 8 m L-shaped room, 2.8 m high, its floor and ceiling one hexagon each (as Blender writes
    n-gons), walls as quads, facing in; groups floor, ceiling, walls."""
    top = 2.8
    lines = ["mtllib room.mtl"]
    corners = [(float(x), float(y)) for x, y in L_SHAPE]
    lines += [f"v {x:g} {y:g} 0" for x, y in corners] + [f"v {x:g} {y:g} {top:g}" for x, y in corners]
    n = len(corners)
    lines += ["g floor", "usemtl floor", "f " + " ".join(str(k + 1) for k in range(n))]  # counter-clockwise: up
    lines += ["g ceiling", "usemtl ceiling", "f " + " ".join(str(n + k + 1) for k in reversed(range(n)))]  # down
    lines += ["g walls", "usemtl walls"]
    for k in range(n):
        a, b = k + 1, (k + 1) % n + 1
        lines.append(f"f {a} {b} {n + b} {n + a}")  # the room on the left of each floor edge: facing in
    (folder / "room.obj").write_text("\n".join(lines) + "\n")
    (folder / "room.mtl").write_text("newmtl floor\nKd 0.3 0.3 0.3\nnewmtl ceiling\nKd 0.8 0.8 0.8\n"
                                     "newmtl walls\nKd 0.6 0.6 0.6\n")
    return str(folder / "room.obj")


def test_an_l_shaped_room_of_hexagons_gets_no_light_outside_the_l(tmp_path, capsys):
    from tests.photometry_files import ies_text

    mesh = l_room(tmp_path)
    scene = Scene.from_mesh(mesh)
    down = scene.planes.normal[:, 2] < -0.9
    assert int(down.sum()) == 1  # one ceiling, not a fan's overlapping pieces facing both ways
    ceiling = scene.mesh.parts["ceiling"]
    assert float(scene.mesh.face_areas[ceiling].sum()) == pytest.approx(48.0, rel=1e-9)
    assert bool((scene.mesh.face_normals[ceiling][:, 2] < -0.99).all())
    spec = {"rules": [{"name": "floor", "select": {"part": "floor"}, "mean_min": 200, "uniformity": 0.4}]}
    (tmp_path / "spec.json").write_text(json.dumps(spec))
    (tmp_path / "down.ies").write_text(ies_text(lumens=-1, exponent=1.5, peak=2500 * 2.5 / (2 * np.pi), watts=25.0))
    assert main(["locate", mesh, "--target", str(tmp_path / "spec.json"), "--luminaire", str(tmp_path / "down.ies"),
                 "--out", str(tmp_path / "out"), "--quiet"]) == 0
    lights = json.loads((tmp_path / "out" / "lights.json").read_text())["lights"]
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert all(row["pass"] for row in report["compliance"])
    where = np.array([light["position"][:2] for light in lights])
    assert bool(inside(np.asarray(L_SHAPE, dtype=float), where).all()), where
    assert len({tuple(np.round(p, 3)) for p in where}) == len(where)  # no two in one place
