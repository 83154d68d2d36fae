"""The edges: pictures (``render``), Radiance scene files (``radiance``), glTF (``gltf``) and strict JSON
files (``json_file``)."""
