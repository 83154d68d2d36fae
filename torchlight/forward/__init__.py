"""Forward light transport: standard lights (``lights``), direct illumination with shadows (``direct``,
``visibility``) and radiosity with interreflections (``radiosity``). Nothing here imports ``inverse``."""
