"""The edges: pictures (``render``) and Radiance scene files (``radiance``)."""
