"""Luminaire photometry: manufacturers' IES LM-63 and EULUMDAT files as intensity distributions."""
import os

from torchlight.errors import TorchlightError
from torchlight.photometry.distribution import Opening, Photometry, Tilt  # noqa: F401


def read_photometry(path: str) -> Photometry:
    """An ``.ies`` or ``.ldt`` file's :class:`Photometry` (type C)."""
    from torchlight.photometry.ies import read_ies
    from torchlight.photometry.ldt import read_ldt

    suffix = os.path.splitext(os.fspath(path))[1].lower()
    if suffix == ".ies":
        return read_ies(path)
    if suffix == ".ldt":
        return read_ldt(path)
    raise TorchlightError(f"{path}: unknown photometric file type {suffix!r}; expected .ies (IES LM-63) or .ldt (EULUMDAT)")
