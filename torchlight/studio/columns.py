"""Per-light columns the studio keeps between edits: each light's light at the page's points (or on the
patches), by the light's key, so an edit computes only the lights that changed."""
from __future__ import annotations

import threading
from collections import OrderedDict


class ColumnCache:
    """At most ``size`` columns by key, the least recently used dropped first."""

    def __init__(self, size: int):
        self.size = size
        self._columns: OrderedDict = OrderedDict()
        self._lock = threading.Lock()

    def get(self, keys: list, compute) -> list:
        """The column of each of ``keys``; those not kept are made by one call ``compute(missing)``
        (``missing``: the distinct keys not kept, sorted; it returns their columns in that order)."""
        with self._lock:
            found = {key: self._columns[key] for key in keys if key in self._columns}
        missing = sorted({key for key in keys if key not in found})
        if missing:
            found.update(zip(missing, compute(missing)))
        with self._lock:
            for key in keys:
                self._columns[key] = found[key]
                self._columns.move_to_end(key)
            while len(self._columns) > self.size:
                self._columns.popitem(last=False)
        return [found[key] for key in keys]

