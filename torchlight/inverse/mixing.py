"""A catalogue's mixed design: each luminaire one of the products.

The design of one product (:mod:`torchlight.inverse.design`) meets every requirement with the fewest of
its luminaires. Its places can often do with a lesser product at some of them (where the requirements
leave light to spare), or with fewer places where a stronger product stands at others. So, from the
best one-product design of a catalogue, single changes are tried and the one that lowers (luminaires,
watts) most is kept, until none does: a light taken out, a light taken out with one other made a
stronger product, or a light made another product. Each light's output stays within its own product's
range (its dimming), every change is judged at the requirements' calculation points by direct plus
interreflected light, as the design was, and the result is checked by the full model (``verify``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from torchlight.forward.direct import irradiance
from torchlight.forward.lights import Lights
from torchlight.inverse.array import meeting_flux
from torchlight.inverse.lightset import standard_lights

MOST_CHANGES = 64  # changes kept at most (each lowers the luminaires or the watts: the search ends anyway)


@dataclass
class Mixed:
    """What :func:`mix_products` chose: ``lights`` (maintained lm, a mixed set where products differ),
    ``kind [L]`` each light's product (an index into the catalogue) and the ``changes`` made."""

    lights: Lights
    kind: torch.Tensor
    changes: list


def mix_products(scene, grid, judge, design: Lights, first: int, products: list, factor: float, params,
                 transport=None, verify=None) -> Mixed | None:
    """The mixed design grown from ``design`` (lights of ``products[first]``, maintained lm) by single
    changes (module doc), each light's output within its product's range at maintenance ``factor``;
    ``grid`` and ``judge`` the requirements' calculation points and their judge
    (:func:`torchlight.inverse.design.grid_requirements`); ``transport`` adds interreflected light;
    ``verify`` (lights -> bool) is the full model's word. None where no change helps, or the full model
    does not confirm the mixed design."""
    if len(design) == 0 or len(products) < 2:
        return None
    device = grid.position.device
    places, planes = design.position.to(device), design.plane
    area = grid.area.double()
    columns = []  # [P] of [D, N]: each product's light per lm at every place of the design
    for product in products:
        unit = standard_lights(scene, places, planes, 1.0, params.light_size, luminaire=product.luminaire)
        block = irradiance(grid.position, grid.normal, unit, scene=scene, samples_per_side=params.samples_per_side,
                           per_light=True, progress=False).double().cpu()
        if transport is not None:
            block = block + transport.indirect_columns(scene, unit, grid.position, grid.normal)
        columns.append(block)
    ranges = torch.tensor([product.flux_range(factor) for product in products], dtype=torch.float64)  # [P, 2]
    # What a light costs per maintained lm: its product's watts (its initial lm where a file gives none).
    rated = [product.full_watts / product.rated_flux for product in products]
    rate = torch.tensor([r / factor if all(math.isfinite(x) for x in rated) else 1.0 / factor for r in rated],
                        dtype=torch.float64)

    def judged(active: list[int], kind: list[int]):
        """``(flux, watts)`` of the lights at ``active`` places, each of product ``kind[i]``; None unmet."""
        block = torch.stack([columns[kind[i]][:, i] for i in active], 1)
        bounds = ranges[[kind[i] for i in active]].unbind(1)
        flux = meeting_flux(judge, block, bounds[1].clone(), area, params, bounds=bounds)
        if flux is None:
            return None
        return flux, float((rate[[kind[i] for i in active]] * flux).sum())

    active, kind = list(range(len(design))), [first] * len(design)
    start = judged(active, kind)
    if start is None:  # the columns' model does not see the design meet them: nothing to grow from
        return None
    best, changes = (len(active), start[1], start[0]), []
    for _ in range(MOST_CHANGES):
        trials = []
        for i in active:  # a light taken out
            trials.append(([j for j in active if j != i], kind, f"light at place {i} taken out"))
        for i in active:  # a light made another product
            for p in range(len(products)):
                if p != kind[i]:
                    trials.append((active, kind[:i] + [p] + kind[i + 1:], f"place {i} made {products[p].name}"))
        found = _best(trials, judged, best)
        if found is None:  # a light taken out with another made a stronger product
            pairs = []
            for i in active:
                rest = [j for j in active if j != i]
                for j in rest:
                    for p in range(len(products)):
                        if p != kind[j] and ranges[p, 1] > ranges[kind[j], 1]:
                            pairs.append((rest, kind[:j] + [p] + kind[j + 1:],
                                          f"light at place {i} taken out, place {j} made {products[p].name}"))
            found = _best(pairs, judged, best)
        if found is None:
            break
        active, kind, flux, watts, text = found
        best = (len(active), watts, flux)
        changes.append(text)
    if not changes:
        return None
    parts = [standard_lights(scene, places[i:i + 1], planes[i:i + 1], best[2][k:k + 1].float().to(device),
                             params.light_size, luminaire=products[kind[i]].luminaire) for k, i in enumerate(active)]
    lights = Lights.mixture(parts)
    if verify is not None and not verify(lights):
        return None
    return Mixed(lights, torch.tensor([kind[i] for i in active], dtype=torch.int64), changes)


def _best(trials, judged, best):
    """Of ``trials`` (``(active, kind, text)``), the one of the fewest lights, then the least watts, that
    meets every requirement and beats ``best`` (``(count, watts, flux)``): ``(active, kind, flux, watts,
    text)``, or None."""
    found = None
    for active, kind, text in trials:
        if not active:
            continue
        met = judged(active, kind)
        if met is None:
            continue
        key = (len(active), met[1])
        if key < (best[0], best[1] * (1 - 1e-6)) and (found is None or key < (len(found[0]), found[3])):
            found = (active, kind, met[0], met[1], text)
    return found


def locate_mixed(draft, first: int, products: list, factor: float):
    """``(result, simulation, kind)``: a requirements design's ``draft`` (a
    :class:`torchlight.inverse.design.Draft` of ``products[first]``) grown into a mixed design of the
    catalogue (:func:`mix_products`) and checked by the full model (its light simulated as the draft's
    would be), ``kind [L]`` each light's product; None where mixing does not help or the full model does
    not confirm it."""
    from torchlight.inverse.design import finish_design

    light = draft.light
    mixed = draft.timed("mixing", mix_products, light.scene, light.grid, light.judge, draft.design.lights, first,
                        products, factor, draft.params, light.transport, light.verify)
    if mixed is None:
        return None
    counts = {}
    for k in mixed.kind.tolist():
        counts[products[k].name] = counts.get(products[k].name, 0) + 1
    layout = f"{draft.design.layout}, mixed: " + ", ".join(f"{n} × {name}" for name, n in counts.items())
    result, simulation = finish_design(draft, mixed.lights, layout, {"mixing_changes": len(mixed.changes)})
    return result, simulation, mixed.kind
