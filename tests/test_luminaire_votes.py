"""The vote op for a photometric luminaire: the CPU kernel against the float64 pure-torch reference, and
its contours through the true luminaire's place when the targets are that luminaire's own light."""
import numpy as np
import pytest
import torch

from tests.photometry_files import ies_text
from torchlight.forward.luminaire import Luminaire, luminaire_irradiance
from torchlight.inverse.voting import plane_tables
from torchlight.ops import luminaire_contour_candidates
from torchlight.photometry.ies import parse_ies
from torchlight.reference import luminaire_contour_candidates_reference
from torchlight.examples import scenes
from torchlight.scene import Scene


def luminaire(symmetry: str, exponent: float) -> Luminaire:
    return Luminaire(parse_ies(ies_text(symmetry=symmetry, exponent=exponent, gamma=np.arange(0, 90.01, 2.5)), "x.ies"))


@pytest.fixture(scope="module")
def room():
    return Scene.from_mesh(scenes.get("room").mesh)


def true_light(scene, lum: Luminaire, flux: float):
    """A luminaire at a ceiling texel centre, aimed down with C = 0 along the ceiling's u; vote points at
    texel centres of the other planes with its light as their targets."""
    atlas = scene.atlas
    ceiling = int(torch.argmin(scene.planes.normal[:, 2]))
    rows = torch.nonzero(atlas.mask & (atlas.texel_plane == ceiling))
    texel = rows[len(rows) // 3]
    position = atlas.centre[texel[0], texel[1]].double()
    rc, centre, normal = scene.texel_points()
    plane = atlas.texel_plane[rc[:, 0], rc[:, 1]]
    pick = torch.nonzero(plane != ceiling)[::23, 0]
    points, normals = centre[pick], normal[pick]
    u = scene.planes.u[ceiling].double()
    e = luminaire_irradiance(points.double(), normals.double(), position[None], scene.planes.normal[ceiling].double()[None],
                             u[None], torch.tensor([flux], dtype=torch.float64), lum)
    return ceiling, texel, points, normals, plane[pick], e


def kernel_and_reference(room, lum: Luminaire, share: float, at_least: int):
    """The kernel's candidates for vote points lit by :func:`true_light` (1500 lm), their targets
    ``share`` of its light, asserted the reference's (at least ``at_least`` of them): ``(ceiling, texel,
    points, vote, flat)``."""
    flux = 1500.0
    ceiling, texel, points, normals, own, e = true_light(room, lum, flux)
    lit = e > 1e-3 * float(e.max())
    points, normals, own, e = points[lit], normals[lit], own[lit], share * e[lit].float()
    frame, grid = plane_tables(room)
    args = (points, normals, e, own, frame, grid, room.atlas.mask)
    vote, flat, pairs = luminaire_contour_candidates(*args, lum, texel=room.atlas.texel, power=flux)
    ref_vote, ref_flat = luminaire_contour_candidates_reference(
        *args, texel=room.atlas.texel, power=flux, c_grid=lum.c, gamma_grid=lum.gamma, table=lum.table)
    assert len(vote) > at_least and pairs > 0
    assert set(zip(vote.tolist(), flat.tolist())) == set(zip(ref_vote.tolist(), ref_flat.tolist()))
    return ceiling, texel, points, vote, flat


@pytest.mark.parametrize("symmetry, exponent", [("rotational", 6.0), ("bilateral C0-C180", 3.0), ("none", 10.0)])
def test_kernel_matches_the_reference_and_the_forward_model(room, symmetry, exponent):
    ceiling, texel, points, vote, flat = kernel_and_reference(room, luminaire(symmetry, exponent), 1.0, 100)
    # Every vote point's contour on the ceiling passes through (or next to) the true luminaire's texel: the
    # op's C and γ are the forward model's (a forward model aimed 90° off gives 39-69 % here).
    W = room.atlas.size[1]
    on_ceiling = room.atlas.texel_plane.reshape(-1)[flat] == ceiling
    row, col = flat // W, flat % W
    near = (row - texel[0]).abs().le(1) & (col - texel[1]).abs().le(1) & on_ceiling
    hit = torch.zeros(len(points), dtype=torch.bool)
    hit[vote[near]] = True
    assert hit.float().mean() > 0.95, hit.float().mean()


@pytest.mark.parametrize("batwing", [False, True])
def test_the_reach_by_the_envelope_keeps_every_corner_of_a_weak_target(room, batwing):
    """Weak targets (a twentieth of the light: a completion's shortfall) reach far; the kernel tests
    corners only within the reach its table's envelope over γ allows, and finds the reference's corners,
    which tests every corner of every plane: for a downlight (cos^6 γ) and for a batwing (its largest
    intensity at 45°, none straight down, where a reach by the light straight below would miss)."""
    gamma = np.arange(0, 90.01, 2.5)
    values = None
    if batwing:
        values = [float(1000.0 * np.sin(np.radians(2 * g)) ** 2 * (g <= 90) * (0.2 + (g > 30))) for g in gamma]
    kernel_and_reference(room, Luminaire(parse_ies(ies_text(exponent=6.0, gamma=gamma, values=values), "x.ies")),
                         0.05, 1000)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_cuda_kernel_matches_the_cpu_kernel(room):
    lum = luminaire("none", 10.0)
    ceiling, texel, points, normals, own, e = true_light(room, lum, 1500.0)
    lit = e > 1e-3 * float(e.max())
    frame, grid = plane_tables(room)
    args = [points[lit], normals[lit], e[lit].float(), own[lit], frame, grid, room.atlas.mask]
    cpu = luminaire_contour_candidates(*args, lum, texel=room.atlas.texel, power=1500.0)
    gpu = luminaire_contour_candidates(*[a.cuda() for a in args], lum, texel=room.atlas.texel, power=1500.0)
    assert torch.equal(cpu[0], gpu[0].cpu()) and torch.equal(cpu[1], gpu[1].cpu()) and cpu[2] == gpu[2]
