"""Memory a job will need, judged before anything is allocated: a size-driving option too large for this
machine is refused in one line that says what would fit, instead of dying in the allocator or being killed
by the operating system minutes later."""
from __future__ import annotations

import os

from torchlight.errors import TorchlightError

SHARE = 0.5  # of the memory available now that one job may plan to use


def available_memory() -> float | None:
    """Bytes of memory available to a new allocation (Linux's MemAvailable), or None where unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def over_budget(need: float) -> float | None:
    """The factor by which ``need`` bytes exceed :data:`SHARE` of the available memory, or None where
    they fit (or the available memory is unknown)."""
    available = available_memory()
    if available is None or need <= SHARE * available:
        return None
    return need / (SHARE * available)


def check_memory(need: float, what: str, fits) -> None:
    """Refuses ``what`` (an option and its value) needing ``need`` bytes where they do not fit;
    ``fits(factor)`` says what would, ``factor`` being how many times too much was asked."""
    factor = over_budget(need)
    if factor is not None:
        raise TorchlightError(f"{what}: about {need / 1e9:.3g} GB to build and use, and "
                              f"{available_memory() / 1e9:.3g} GB are available; {fits(factor)}")
