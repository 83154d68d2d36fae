"""What the designer wants on the surfaces: the :class:`Intent` (``intent``), the target base
(``target``), targets from vertex properties, colours, faces or samples (``targets``; samples files:
``samples``), paint specs (``paint``), the target a command line names (``load``) and the report of how
lights meet it (``report``). A simulation of known lights as a target is the forward model's
(:mod:`torchlight.forward.simulated`)."""
