"""What the designer wants on the surfaces: targets from vertex properties, colours, sample files or a
forward simulation (``targets``)."""
