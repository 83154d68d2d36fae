"""``torchlight export``: a locate's lights on its mesh as glTF and Radiance."""
from __future__ import annotations

import json
import os

import numpy as np
import torch

from torchlight.cli.arguments import load_scene_and_lights, show_bars, surface_albedo
from torchlight.cli.outputs import write_file
from torchlight.errors import TorchlightError
from torchlight.progress import one_bar


def cmd_export(args) -> None:
    """A locate's (or any folder's) lights.json on its mesh, for other tools: glTF, Radiance."""
    from torchlight.forward.radiosity import simulate

    if not (args.gltf or args.radiance):
        raise TorchlightError("export: say what to write: --gltf FILE.glb and/or --radiance FILE.rad")
    binary_gltf = bool(args.gltf) and args.gltf.lower().endswith(".glb")
    if args.gltf and not (binary_gltf or args.gltf.lower().endswith(".gltf")):
        raise TorchlightError(f"--gltf {args.gltf}: expected a file name ending .glb (binary glTF) or .gltf (JSON)")
    lights_path = os.path.join(args.dir, "lights.json")
    mesh_arg = args.mesh
    if mesh_arg is None:
        try:
            with open(os.path.join(args.dir, "locate.json"), encoding="utf-8") as f:
                mesh_arg = json.load(f).get("mesh")
        except (OSError, json.JSONDecodeError):
            mesh_arg = None
        if not mesh_arg:
            raise TorchlightError(f"{args.dir}: no locate.json naming its mesh; give --mesh MESH")
    scene, lights = load_scene_and_lights(mesh_arg, lights_path, args, device=torch.device("cpu"), light_size=None)
    albedo, _ = surface_albedo(args, scene, classes=True)  # the mesh's reflectances, the class defaults
    mesh = scene.mesh
    written = []
    if args.gltf:
        from torchlight.io.gltf import glb_bytes, gltf_text

        with one_bar(show_bars(args), desc="simulate"):
            sim = simulate(scene, lights, bounces=args.bounces, albedo=albedo, progress=False)
        arrays = (mesh.vertices, mesh.input_faces, sim.at_vertices().numpy(), lights)
        options = {"name": os.path.basename(mesh.source), "parts": mesh.input_parts()}
        data = glb_bytes(*arrays, **options) if binary_gltf else gltf_text(*arrays, **options).encode()
        write_file(args.gltf, data)
        written.append(args.gltf)
    if args.radiance:
        from torchlight.io.radiance import luminaire_data, scene_to_rad

        per_face = albedo
        if not isinstance(albedo, float):  # the kept faces' reflectances onto the file's faces (others grey)
            per_face = np.full(len(mesh.input_faces), 0.5)
            per_face[mesh.face_index] = albedo
        kinds = [] if lights.luminaire is None else list(lights.luminaire) if lights.mixed else [lights.luminaire]
        # Each distribution beside the scene, named by its absolute path (one per product of a mixed design).
        stem = os.path.splitext(os.path.abspath(args.radiance))[0]
        data_files = [f"{stem}.dat"] if len(kinds) == 1 else [f"{stem}_{j + 1}.dat" for j in range(len(kinds))]
        if kinds and any(c.isspace() for c in stem):
            raise TorchlightError(f"export --radiance {args.radiance}: Radiance cannot name a data file whose path "
                                  "has spaces; write it elsewhere")
        text = scene_to_rad(mesh.vertices, mesh.input_faces, lights, albedo=per_face,
                            data_file=data_files[:len(kinds)] or None)
        for data_file, luminaire in zip(data_files, kinds):
            write_file(data_file, luminaire_data(luminaire).encode())
            written.append(data_file)
        write_file(args.radiance, text.encode())
        written.append(args.radiance + " (illuminance in lx = 179 x rtrace -I)")
    print(f"{len(lights)} lights on {mesh_arg}; wrote " + ", ".join(written))
