"""Where lights must go: vote points (``sampling``), votes (``voting``), peaks (``extract``), the
pipeline (``locate``), light powers (``powers``, ``standard_power``), interreflections in the loop
(``interreflect``) and reading vote patterns (``diagnose``)."""
