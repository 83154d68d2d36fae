"""Output folders written whole or not at all, and the lines that say what was written."""
from __future__ import annotations

import contextlib
import os
import shutil
import tempfile

from torchlight.errors import TorchlightError


@contextlib.contextmanager
def output_dir(path: str, written: list[str] | None = None):
    """Yields a private folder whose files are moved into ``path`` only if the block succeeds, so a
    failed run never leaves files that look complete. Every file written, by its path in the folder,
    goes into ``written``, or is named by a line printed at the end of the block (:func:`wrote`)."""
    check_out(path)
    created = not os.path.isdir(path)
    try:
        os.makedirs(path, exist_ok=True)
        staging = tempfile.mkdtemp(prefix=".partial-", dir=path)
    except OSError as error:
        raise TorchlightError(f"--out {path}: the folder cannot be created or written ({error.strerror})") from None
    ok = False
    try:
        yield staging
        clash = _clash(staging, path)
        if clash is not None:  # found before anything moves: the run leaves the folder as it was
            written, there = clash
            kind = lambda entry: "a folder" if os.path.isdir(entry) else "a file"  # noqa: E731
            raise TorchlightError(f"--out {path}: {there} is {kind(there)}, where this run writes {kind(written)} "
                                  "of that name; move it or give another --out")
        files = _files_under(staging)
        _move_into(staging, path)
        ok = True
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        if created and not ok and not os.listdir(path):
            os.rmdir(path)
    if written is None:
        print(wrote(path, files))
    else:
        written += files


def wrote(path: str, files: list[str], notes: dict[str, str] | None = None) -> str:
    """The line that names the ``files`` written into folder ``path`` (``notes``: a few words after a
    file's name)."""
    notes = notes or {}
    return f"wrote {path}: " + ", ".join(f"{name} ({notes[name]})" if name in notes else name for name in files)


def _files_under(folder: str) -> list[str]:
    """Every file under ``folder``, by its path in it: the folder's own first, then each subfolder's."""
    found = []
    for root, dirs, names in os.walk(folder):
        dirs.sort()
        rel = os.path.relpath(root, folder)
        found += [name if rel == "." else os.path.join(rel, name) for name in sorted(names)]
    return found


def _move_into(source: str, destination: str) -> None:
    """Moves the entries of folder ``source`` into ``destination``: files replace files of their name, a
    folder goes into one of its name entry by entry (a variant's folder from an earlier run)."""
    for name in sorted(os.listdir(source)):
        src, dst = os.path.join(source, name), os.path.join(destination, name)
        if os.path.isdir(src) and os.path.isdir(dst):
            _move_into(src, dst)
        else:
            os.replace(src, dst)


def _clash(source: str, destination: str) -> tuple[str, str] | None:
    """The first ``(entry of source, entry of destination)`` that :func:`_move_into` cannot move: a
    file where a folder of its name is, or a folder where a file is; None if all can move."""
    for name in sorted(os.listdir(source)):
        src, dst = os.path.join(source, name), os.path.join(destination, name)
        if os.path.isdir(src) and os.path.isdir(dst):
            clash = _clash(src, dst)
            if clash is not None:
                return clash
        elif os.path.lexists(dst) and (os.path.isdir(src) or (os.path.isdir(dst) and not os.path.islink(dst))):
            return src, dst
    return None


def check_out(path: str) -> None:
    """Refuses an output folder that cannot be one before any work: a file of that name, or a file (or
    an unwritable folder) where one of its parents would go."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise TorchlightError(f"--out {path}: a file of that name exists; give a folder")
    parent = os.path.dirname(os.path.abspath(path))
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent):
        raise TorchlightError(f"--out {path}: {parent} is a file, so the folder cannot be created there")
    if not os.access(parent if not os.path.isdir(path) else path, os.W_OK | os.X_OK):
        raise TorchlightError(f"--out {path}: {parent if not os.path.isdir(path) else path} is not writable")


def write_file(path: str, data: bytes) -> None:
    """``data`` into ``path``, whole or not at all."""
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise TorchlightError(f"{path}: its folder does not exist")
    tmp = f"{path}.partial"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)
