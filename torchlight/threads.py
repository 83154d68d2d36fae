"""Threads on a busy machine: the command's thread pools sized to the cores other programs leave free.

torch's OpenMP pool (and open3d's, a runtime of its own) splits every op over all cores and waits at its
end for the slowest thread. Where other programs hold the cores, each op then waits for a thread the
system has put aside for a time slice: ``torchlight locate builtin:office --target builtin:office`` took
18.5 s with two busy processes on 2 cores against 2.3 s with one thread (and 0.82 s on a quiet machine).
So a command counts the programs running beside it when it starts and takes the cores that are left
(at least one); ``OMP_NUM_THREADS`` set by the user is left as it is.
"""
from __future__ import annotations

import os
import time

SAMPLES = 5  # reads of the run queue, the fewest counted: a program that runs only for a moment is not load
INTERVAL = 0.004  # s between them


def others_running(samples: int = SAMPLES, interval: float = INTERVAL) -> int | None:
    """How many threads of other programs are running or ready to run now (the run queue of
    ``/proc/loadavg`` less this process's own), the fewest of ``samples`` reads; None where the
    system does not say (not Linux)."""
    fewest = None
    for k in range(samples):
        try:
            with open("/proc/loadavg", encoding="ascii") as f:
                running = int(f.read().split()[3].split("/")[0])
        except (OSError, ValueError, IndexError):
            return None
        fewest = running if fewest is None else min(fewest, running)
        if k + 1 < samples:
            time.sleep(interval)
    return max(0, fewest - 1)  # the reading thread itself is running


def free_cores() -> int | None:
    """The cores this process may use that no other program is using now (at least 1), or None where
    that cannot be told."""
    others = others_running()
    if others is None:
        return None
    return max(1, len(os.sched_getaffinity(0)) - others)


def fit_threads_to_load() -> int | None:
    """Sizes torch's thread pool, and through ``OMP_NUM_THREADS`` open3d's (loaded later, and this
    process's children), to :func:`free_cores`; returns the threads chosen, or None where
    ``OMP_NUM_THREADS`` is set already or the load cannot be read (nothing changed)."""
    if os.environ.get("OMP_NUM_THREADS"):
        return None
    cores = free_cores()
    if cores is None:
        return None
    import torch  # noqa: PLC0415  (imported by every command already)

    threads = min(torch.get_num_threads(), cores)
    torch.set_num_threads(threads)
    os.environ["OMP_NUM_THREADS"] = str(threads)
    return threads
