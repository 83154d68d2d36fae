"""``torchlight studio``: the local web app."""
from __future__ import annotations


from torchlight.cli.arguments import luminaire_argument, mesh_source


def cmd_studio(args) -> None:
    import uvicorn

    from torchlight.studio.server import create_app

    source, _ = mesh_source(args.mesh)
    if args.unit != "m":  # read here in its unit: the studio works in metres
        from torchlight.scene.mesh import load_mesh

        source = load_mesh(source, unit=args.unit)
    luminaire = luminaire_argument(args.luminaire)
    app = create_app(source, args.mesh, max_upload=int(args.max_upload * (1 << 20)), luminaire=luminaire)
    light = f", luminaire {args.luminaire}" if luminaire is not None else ""
    print(f"torchlight studio on http://{args.host}:{args.port} ({args.mesh}{light}); open it in a browser, Ctrl+C stops it")
    uvicorn.run(app, host=args.host, port=args.port, log_level="warning")
