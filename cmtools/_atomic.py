"""Atomic file output: write to a temporary name in the target folder, then rename.

A crash, an exception or Ctrl-C inside the ``with`` block leaves no file under the target
name (an existing file stays as it was) and removes the temporary file. A SIGKILL leaves the
temporary ``.<name>.cmtools-<host>-<pid>-<random><suffix>.part``, which
:func:`cmtools.outputs.clean_stale` removes once that pid is gone.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import Iterator

__all__ = ["atomic_path", "atomic_write_text", "atomic_write_bytes", "temp_tag"]


def temp_tag() -> str:
    """``<host hash>-<pid>``: the owner part of every temporary name, so that
    :func:`cmtools.outputs.clean_stale` can tell a dead run's leftovers from a live run's."""
    import hashlib
    import socket

    host = hashlib.sha256(socket.gethostname().encode("utf-8")).hexdigest()[:8]
    return f"{host}-{os.getpid()}"


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``target``; rename it to ``target`` on success.

    Parameters
    ----------
    target : path-like
        Final file name. Its folder is created if needed.
    suffix : str, optional
        Suffix of the temporary name (defaults to the target's suffix, so that libraries
        that look at the extension behave).
    """
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    _clean_stale_temps(target)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{target.name}.cmtools-{temp_tag()}-", suffix=(target.suffix if suffix is None else suffix) + ".part",
        dir=target.parent,
    )
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        if tmp_path.exists():   # mkstemp creates 0600; give the file the usual permissions
            os.chmod(tmp_path, 0o666 & ~_umask())
        os.replace(tmp_path, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise


def _clean_stale_temps(target: Path) -> None:
    """Remove temporaries of ``target`` left by runs that died (SIGKILL, power loss)."""
    import contextlib

    from cmtools.outputs import _TEMP, _pid_alive

    host = temp_tag().split("-")[0]
    for p in target.parent.glob(f".{glob_escape(target.name)}.cmtools-*"):
        m = _TEMP.match(p.name)
        if m and p.is_file() and m["host"] == host and not _pid_alive(int(m["pid"])):
            with contextlib.suppress(OSError):
                p.unlink()


def glob_escape(name: str) -> str:
    import glob

    return glob.escape(name)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(target: str | os.PathLike, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``target`` atomically and return the target path."""
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding=encoding)
    return Path(target)


def atomic_write_bytes(target: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``target`` atomically and return the target path."""
    with atomic_path(target) as tmp:
        tmp.write_bytes(data)
    return Path(target)
