"""Where lights must go: vote points (``sampling``), votes (``voting``), peaks (``extract``), a run's
points and mount (``problem``), a run at a standard power (``run``: residual passes, refinement,
completion, snap), the power sweep (``standard_power``), the entry over both (``locate``), light powers
(``powers``), interreflections in the loop (``interreflect``) and reading vote patterns (``diagnose``;
its picture is :func:`torchlight.io.render.render_diagnosis`)."""
