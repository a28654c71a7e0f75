"""Writing an export into a directory: all its files or none, even when the writer is killed.

The files go into a temporary folder beside the target (:data:`TEMP_PREFIX`), synced, then swapped in for it in
one atomic rename (Linux ``renameat2(RENAME_EXCHANGE)``; elsewhere two renames, and a target lost between them
is restored by the next export). ``tests/test_export_kill.py`` kills a writer at random moments.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from robot.errors import ExportError

__all__ = ["TEMP_PREFIX", "write_export"]

#: Prefix of the temporary folders an export is written to, beside the target directory.
TEMP_PREFIX = ".hop-export-"


def _libc_exchange() -> Any:
    """Return glibc's renameat2, or None where it does not exist."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.renameat2
    except (OSError, AttributeError):
        return None


_RENAMEAT2 = _libc_exchange()
_AT_FDCWD, _RENAME_EXCHANGE = -100, 2


def _exchange(a: Path, b: Path) -> bool:
    """Swap two directories atomically (Linux renameat2); False where the system cannot."""
    if _RENAMEAT2 is None:
        return False
    if _RENAMEAT2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    errno = ctypes.get_errno()
    if errno in (22, 38, 95):  # EINVAL, ENOSYS, EOPNOTSUPP: not on this file system
        return False
    raise OSError(errno, os.strerror(errno), str(b))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _stale_folders(target: Path) -> list[Path]:
    """Temporary folders of earlier exports into ``target`` whose process is gone."""
    found = []
    for folder in (target.parent, target):
        prefix = f".{target.name}{TEMP_PREFIX}" if folder == target.parent else TEMP_PREFIX
        if not folder.is_dir():
            continue
        for entry in folder.iterdir():
            if not entry.name.startswith(prefix) or not entry.is_dir() or entry.is_symlink():
                continue
            pid = entry.name[len(prefix) :].split("-", 1)[0]
            if not (pid.isdigit() and _alive(int(pid)) and int(pid) != os.getpid()):
                found.append(entry)
    return found


def _recover(target: Path) -> None:
    """Remove stale temporary folders; a target lost between two renames gets its previous set back."""
    for stale in _stale_folders(target):
        if stale.name.endswith("-old") and not target.exists():
            os.replace(stale, target)
        else:
            shutil.rmtree(stale, ignore_errors=True)


def _fill(scratch: Path, target: Path, files: Mapping[str, bytes]) -> None:
    """Write ``files`` into ``scratch`` (synced), and link the target's other files beside them."""
    if target.is_dir():
        for entry in target.iterdir():
            if entry.name in files or entry.name.startswith(TEMP_PREFIX):
                continue
            if entry.is_dir() and not entry.is_symlink():
                raise ExportError(
                    f"cannot write the export into {target}: it holds the folder {entry.name}; "
                    "export into a directory of its own (new, or holding only files)"
                )
            try:
                os.link(entry, scratch / entry.name, follow_symlinks=False)
            except OSError:
                shutil.copy2(entry, scratch / entry.name, follow_symlinks=False)
    for name, content in files.items():
        with open(scratch / name, "wb") as handle:
            handle.write(content)
            handle.flush()
            os.fsync(handle.fileno())


def write_export(out_dir: str | os.PathLike[str], files: Mapping[str, bytes]) -> list[Path]:
    """Write the files into ``out_dir`` (created if needed), all of them or none.

    The files are written into a temporary folder beside ``out_dir`` (``.<name>.hop-export-<pid>-…``,
    together with links to the directory's other files), synced, then swapped in for ``out_dir`` in
    one atomic rename (Linux ``renameat2(RENAME_EXCHANGE)``; elsewhere two renames, and a target lost
    between them is restored by the next export). A failed or killed export leaves the previous set
    as it was; temporary folders of killed exports are removed by the next export into the same place.

    Raises:
        ExportError: The directory cannot be created or written.
    """
    target = Path(out_dir).absolute()
    if target.exists() and (not target.is_dir() or target.is_symlink()):
        raise ExportError(f"cannot write the export into {out_dir}: it exists and is not a directory")
    if target in (Path.cwd(), *Path.cwd().parents):
        raise ExportError(f"cannot write the export into {out_dir}: it is the current directory; name a folder for it")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        _recover(target)
        scratch = Path(tempfile.mkdtemp(prefix=f".{target.name}{TEMP_PREFIX}{os.getpid()}-", dir=target.parent))
        try:
            _fill(scratch, target, files)
            if not target.exists():
                os.rename(scratch, target)
            elif _exchange(scratch, target):
                shutil.rmtree(scratch)
            else:
                old = scratch.with_name(scratch.name + "-old")
                os.rename(target, old)
                os.rename(scratch, target)
                shutil.rmtree(old)
        finally:
            if scratch.exists():
                shutil.rmtree(scratch, ignore_errors=True)
    except OSError as error:
        raise ExportError(f"cannot write the export into {out_dir}: {error}") from None
    return [Path(out_dir) / name for name in files]
