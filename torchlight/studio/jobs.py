"""The studio's background work: locates run on the studio's worker thread, one at a time, each a
:class:`torchlight.progress.Job` that the page watches (a WebSocket) and may cancel.

All of the studio's torch work (building a scene, locating, the achieved view) runs on that one worker
thread (:func:`worker`): torch's OpenMP threads serve the thread that first ran parallel work, and
parallel work from a second thread ran a locate 40 % slower on two cores (1.7 s against 2.4 s, office)."""
from __future__ import annotations

import logging
import secrets
import threading
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Callable

from torchlight.errors import TorchlightError
from torchlight.progress import Cancelled, Job

KEPT_JOBS = 16  # finished jobs whose state (and result) stay readable
log = logging.getLogger("torchlight.studio")


def worker() -> ThreadPoolExecutor:
    """The one thread the studio's torch work runs on."""
    return ThreadPoolExecutor(max_workers=1, thread_name_prefix="torchlight-studio")


class Busy(TorchlightError):
    """Another job is still running."""


@dataclass
class Entry:
    id: str
    job: Job = field(default_factory=Job)
    status: str = "running"  # running | done | cancelled | failed
    result: dict | None = None
    error: str | None = None
    finished: threading.Event = field(default_factory=threading.Event)

    def state(self, with_result: bool = True) -> dict:
        out = {"id": self.id, "status": self.status, **self.job.snapshot()}
        if self.error is not None:
            out["error"] = self.error
        if with_result and self.result is not None:
            out["result"] = self.result
        return out


class Jobs:
    """Starts work on the ``executor`` (:meth:`start`), one at a time, and keeps the last ``KEPT_JOBS``
    states."""

    def __init__(self, executor: ThreadPoolExecutor):
        self._executor = executor
        self._lock = threading.Lock()
        self._entries: OrderedDict[str, Entry] = OrderedDict()

    def start(self, work: Callable[[], dict]) -> Entry:
        """Runs ``work`` (returning the result as a dict) on the executor; :class:`Busy` if one runs."""
        with self._lock:
            if any(e.status == "running" for e in self._entries.values()):
                raise Busy("a locate is already running (cancel it or wait)")
            entry = Entry(id=secrets.token_hex(8))
            self._entries[entry.id] = entry
            while len(self._entries) > KEPT_JOBS:
                self._entries.popitem(last=False)
        self._executor.submit(self._run, entry, work)
        return entry

    @staticmethod
    def _run(entry: Entry, work) -> None:
        result, error, status = None, None, "failed"
        try:
            with entry.job.running():
                try:
                    result = work()
                    entry.job.report("done")
                    status = "done"
                except Cancelled:
                    status = "cancelled"
                except TorchlightError as failure:
                    error = (str(failure).splitlines() or [type(failure).__name__])[0]
                except Exception as failure:  # a bug, not the user's input: logged whole, reported in one line
                    log.exception("locate job %s failed", entry.id)
                    error = f"internal error ({type(failure).__name__}: {failure})"
            # Its clock stopped with the work: whoever reads the state from here on reads the same elapsed time.
            entry.result, entry.error, entry.status = result, error, status
        finally:
            entry.finished.set()

    def running(self) -> Entry | None:
        """The job running now (at most one), or None."""
        with self._lock:
            return next((e for e in self._entries.values() if e.status == "running"), None)

    def get(self, job_id: str) -> Entry | None:
        with self._lock:
            return self._entries.get(job_id)

    def cancel(self, job_id: str) -> Entry | None:
        entry = self.get(job_id)
        if entry is not None:
            entry.job.cancel()
        return entry
