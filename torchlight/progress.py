"""Progress and cancellation of long work (a locate) that another thread watches: the studio's jobs.

The work calls :func:`checkpoint` at its stage boundaries and in its inner loops. Outside a job that
costs nothing; inside one (:meth:`Job.running`, on the thread doing the work) it records the stage and
an estimate of the fraction done, and raises :class:`Cancelled` once the job was cancelled. A context
variable carries the job, so no signature between the caller and the loops has to pass it on.
"""
from __future__ import annotations

import contextvars
import threading
import time
from contextlib import contextmanager

from torchlight.errors import TorchlightError

# Each stage's share of a locate's progress bar (start, end). The counts inside a stage (sweep runs,
# lights added) have no known end: the bar approaches a stage's end as done / (done + 2).
STAGES = {"sampling": (0.0, 0.05), "power sweep": (0.05, 0.55), "voting": (0.05, 0.55),
          "completion": (0.55, 0.92), "polish": (0.92, 0.99), "done": (1.0, 1.0),
          # a simulation's (on its own: inside a locate the bar never goes back, only the stage name shows)
          "direct light": (0.0, 0.6), "gather rays": (0.6, 0.95), "bounces": (0.95, 0.99)}

_current: contextvars.ContextVar["Job | None"] = contextvars.ContextVar("torchlight_job", default=None)


class Cancelled(TorchlightError):
    """The job was cancelled: the work stopped at its next checkpoint, and left no result."""


class Job:
    """Long work's state as its watchers see it: ``stage`` (a name), ``fraction`` (0-1, never going
    back), ``elapsed`` (s); :meth:`cancel` stops it at its next checkpoint. Thread-safe."""

    def __init__(self):
        self._cancelled = threading.Event()
        self._lock = threading.Lock()
        self.stage, self.fraction = "queued", 0.0
        self.started, self.ended = time.perf_counter(), None  # ended: when running() left (elapsed stops)
        # The part of the work being done (one variant of several: its stages fill its share of the bar).
        self._part, self._parts, self._label, self._within = 0, 1, "", 0.0

    def cancel(self) -> None:
        self._cancelled.set()

    @property
    def cancelled(self) -> bool:
        return self._cancelled.is_set()

    def begin_part(self, index: int, count: int, label: str = "") -> None:
        """The work from here on is part ``index`` of ``count`` (a variant of several, named ``label``):
        its stages fill that share of the bar, one bar for all the parts."""
        with self._lock:
            self._part, self._parts, self._label, self._within = index, count, label, 0.0
            self.fraction = max(self.fraction, index / count)

    def report(self, stage: str, done: float | None = None, fraction: float | None = None) -> None:
        within = fraction if fraction is not None else 0.0 if done is None else done / (done + 2.0)
        with self._lock:
            start, end = STAGES.get(stage, (self._within, self._within))
            self._within = max(self._within, start + (end - start) * within)
            self.stage = f"{self._label}: {stage}" if self._label else stage
            self.fraction = max(self.fraction, (self._part + self._within) / self._parts)

    def snapshot(self) -> dict:
        with self._lock:
            end = self.ended if self.ended is not None else time.perf_counter()
            return {"stage": self.stage, "fraction": round(self.fraction, 4), "elapsed": round(end - self.started, 3)}

    @contextmanager
    def running(self):
        """Makes this the job of the work done inside (on this thread)."""
        token = _current.set(self)
        try:
            yield self
        finally:
            _current.reset(token)
            with self._lock:
                self.ended = time.perf_counter()


@contextmanager
def one_bar(enabled: bool, desc: str = "locate"):
    """One progress bar on stderr for the long work inside (a locate on the CLI), drawn from its
    checkpoints by a watcher thread: its stage and fraction done, instead of a bar per inner loop.
    Yields the :class:`Job` it draws (work in several parts tells it :meth:`Job.begin_part`).
    Disabled (no bar, no thread): nothing but the work, and None."""
    if not enabled:
        yield None
        return
    import shutil

    from tqdm.auto import tqdm

    job, stop = Job(), threading.Event()
    # A terminal that reports no size (a bare pseudo-terminal) would hide the bar: 100 x 24 then.
    size = shutil.get_terminal_size((100, 24))
    bar = tqdm(total=100, desc=desc, bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}", leave=False,
               ncols=size.columns, nrows=size.lines)

    def draw(fraction: float, stage: str) -> None:
        bar.n = round(100 * fraction)
        bar.set_description_str(f"{desc} ({stage})", refresh=True)

    def watch():
        while not stop.wait(0.25):
            state = job.snapshot()
            draw(state["fraction"], state["stage"])

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    try:
        with job.running():
            yield job
        draw(1.0, "done")
    finally:
        stop.set()
        watcher.join()
        bar.close()


def checkpoint(stage: str | None = None, done: float | None = None, fraction: float | None = None) -> None:
    """Inside a job: raises :class:`Cancelled` if it was cancelled, else records ``stage`` (None: the
    same) and ``done`` (a count within it, of no known end) or ``fraction`` (0-1 of it). Outside a job:
    nothing."""
    job = _current.get()
    if job is None:
        return
    if job.cancelled:
        raise Cancelled("cancelled")
    if stage is not None:
        job.report(stage, done, fraction)
