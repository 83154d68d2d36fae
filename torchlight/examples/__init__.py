"""What ships with torchlight to try it on: the built-in scenes with the known lights that light them
(``scenes``: ``builtin:NAME`` for a mesh) and the paint specs a designer would paint on them (``specs``:
``builtin:NAME`` for a target). Content, not model: the scene, intent and forward packages know
nothing of it but the names of the specs."""
