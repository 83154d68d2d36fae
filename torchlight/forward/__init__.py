"""Forward light transport: standard lights (``lights``), direct illumination with shadows (``direct``,
``visibility``), radiosity with interreflections (``radiosity``) and the direct light of known lights as a
target (``simulated``). Nothing here imports ``inverse``."""
