"""Output safety: check the target first, safe names, sets of files replaced as one unit.

Every command that writes goes through these helpers, so that bad output paths are refused
before any work, nothing is written outside the output folder, a reader never takes a
half-replaced report for a whole one, and only files cmtools wrote are ever removed.

Public API::

    check_output_file(path, option)     a file target: not a folder, below a folder, writable
    check_output_dir(path, option)      a folder target: not a file, writable
    safe_stem(name, taken)              a file-name stem that stays inside its folder and
                                        does not collide with ``taken`` (case-insensitively)
    OutputSet(folder, ...)              write files into a staging folder, then put them in
                                        place as one unit with ``manifest.json`` written last
    verify_output_set(folder)           (complete, problems): is the set whole?
    clean_stale(folder)                 remove temporary files of cmtools runs that died
    folder_lock(folder)                 serialise runs on one folder (owner pid recorded)
    atomic_path, atomic_write_text      one file written atomically (temporary name + rename)
    frame_rows(frame)                   a table as JSON-ready rows (NaN -> null)
    sha256_file(path)                   hex SHA-256 of a file

Temporary names are ``.<name>.cmtools-<host>-<pid>-<random>.part`` (files) and
``...stage`` (folders): the owner's host and pid tell :func:`clean_stale` whether the run that
made them is gone, so a run still going is never disturbed.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import shutil
import socket
import tempfile
import time
import unicodedata
from pathlib import Path
from typing import Callable, Iterator

from cmtools._atomic import atomic_path, atomic_write_text, temp_tag
from cmtools._json import frame_rows
from cmtools.errors import InputError

__all__ = ["check_output_file", "check_output_dir", "safe_stem", "OutputSet",
           "verify_output_set", "read_manifest", "clean_stale", "folder_lock", "atomic_path",
           "atomic_write_text", "frame_rows", "sha256_file", "MANIFEST"]

#: name of the manifest written last into every output set
MANIFEST = "manifest.json"
_TEMP = re.compile(r"^\..*\.cmtools-(?P<host>[0-9a-f]{8})-(?P<pid>\d+)-[^/]*\.(part|stage)$")
_FORBIDDEN = set('/\\<>:"|?*\'`$&;!#%{}[]()^~=+,@')


# --------------------------------------------------------------------------- target checks
def _nearest_existing(path: Path) -> Path:
    p = path
    while not p.exists():
        if p.is_symlink():          # a dangling link: refuse rather than follow
            return p
        if p.parent == p:
            break
        p = p.parent
    return p


def _check_parent(path: Path, option: str) -> None:
    anc = _nearest_existing(path.parent if path.parent != Path("") else Path("."))
    if anc.is_symlink() and not anc.exists():
        raise InputError(f"{option}: must be below an existing folder, got {str(path)!r} "
                         f"(dangling link {str(anc)!r})")
    if not anc.is_dir():
        raise InputError(f"{option}: must be below a folder, got {str(path)!r} "
                         f"({str(anc)!r} is a file)")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise InputError(f"{option}: must be in a writable folder, got {str(path)!r} "
                         f"({str(anc)!r} is not writable)")


def check_output_file(path, option: str = "--output", *, suffixes=None) -> Path:
    """Check a file target before any work: not an existing folder, below a folder (not a
    file), in a writable folder, with an allowed suffix. Creates nothing.

    Parameters
    ----------
    path : path-like
        The target file.
    option : str
        The CLI option (or argument) that named it, for the error line.
    suffixes : sequence of str, optional
        Allowed suffixes (lower case, with the dot), e.g. ``(".h5", ".hdf5")``.
    """
    p = Path(path)
    if str(path) == "" or p.name in ("", ".", ".."):
        raise InputError(f"{option}: must be a file name, got {str(path)!r}")
    if p.is_dir():
        raise InputError(f"{option}: must be a file, got the existing folder {str(path)!r}")
    if suffixes and p.suffix.lower() not in suffixes:
        raise InputError(f"{option}: must end in {' or '.join(suffixes)}, got {str(path)!r}")
    _check_parent(p, option)
    if p.exists() and not os.access(p, os.W_OK) and not os.access(p.parent, os.W_OK):
        raise InputError(f"{option}: must be writable, got {str(path)!r}")
    return p


def check_output_dir(path, option: str = "--output") -> Path:
    """Check a folder target before any work: not an existing file, and the folder (or its
    nearest existing parent) is a writable folder. Creates nothing."""
    p = Path(path)
    if str(path) == "":
        raise InputError(f"{option}: must be a folder name, got ''")
    if p.exists() and not p.is_dir():
        raise InputError(f"{option}: must be a folder, got the existing file {str(path)!r}")
    if p.is_dir():
        if not os.access(p, os.W_OK | os.X_OK):
            raise InputError(f"{option}: must be a writable folder, got {str(path)!r}")
        return p
    _check_parent(p, option)
    return p


# --------------------------------------------------------------------------- names
def safe_stem(name: str, taken=None, *, max_bytes: int = 96) -> str:
    """A file-name stem made from a user's name that stays inside its folder.

    Letters and digits of any script, ``-``, ``_`` and ``.`` are kept (Unicode NFC); every
    other character becomes ``_``; leading dots are dropped (never ``.``, ``..`` or a hidden
    name); an empty result is ``"unnamed"``; the stem is cut to ``max_bytes`` of UTF-8. When
    the result differs from ``name`` or is in ``taken`` (compared case-insensitively, as
    macOS and Windows file systems do), 8 hex digits of the SHA-256 of ``name`` are appended,
    so distinct names never share a stem. ``taken`` (a set) gets the new stem added.
    """
    text = unicodedata.normalize("NFC", str(name))
    out = "".join(ch if (ch.isalnum() or ch in "-_.") and ch not in _FORBIDDEN
                  and unicodedata.category(ch)[0] != "C" else "_" for ch in text)
    out = out.lstrip(".").rstrip(". ")
    if not out.strip("_"):
        out = "unnamed"
    while len(out.encode("utf-8")) > max_bytes:
        out = out[:-1]
    digest = hashlib.sha256(str(name).encode("utf-8", "surrogatepass")).hexdigest()
    keys = {t.casefold() for t in taken} if taken is not None else set()
    if out != text or out.casefold() in keys:
        out = f"{out}-{digest[:8]}"
        n = 2
        while out.casefold() in keys:
            out = f"{out.rsplit('-', 1)[0]}-{digest[:8]}{n}"
            n += 1
    if taken is not None:
        taken.add(out)
    return out


def _inside(folder: Path, rel: str) -> Path:
    """``folder / rel`` after checking that ``rel`` is a plain relative path."""
    parts = Path(rel).parts
    if (not parts or Path(rel).is_absolute() or any(p in ("", ".", "..") for p in parts)
            or "\\" in rel):
        raise InputError(f"output name: must be a relative path inside the output folder, "
                         f"got {rel!r}")
    return folder.joinpath(*parts)


# --------------------------------------------------------------------------- stale files
def _pid_alive(pid: int) -> bool:
    """Whether process ``pid`` runs. A zombie (dead, not yet reaped: a killed batch's pool
    worker whose new parent has not collected it) answers signal 0 but writes nothing more,
    so it counts as dead where ``/proc`` says so."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError:  # pragma: no cover
        return True
    try:
        stat = Path(f"/proc/{pid}/stat").read_text(encoding="ascii", errors="replace")
    except OSError:                     # no /proc (not Linux), or it went meanwhile
        return True
    return stat.rpartition(")")[2].split()[:1] != ["Z"]


def _host_tag() -> str:
    return temp_tag().split("-")[0]


def clean_stale(folder, *, max_age_s_other_host: float = 7 * 86400) -> list[Path]:
    """Remove temporary files and staging folders left in ``folder`` by cmtools runs that
    died (their pid no longer runs on this host). A run still going is never touched; temps
    of another host (a shared file system) only when older than ``max_age_s_other_host``.
    Returns what was removed."""
    folder = Path(folder)
    removed = []
    try:
        entries = list(folder.iterdir())
    except OSError:
        return removed
    host = _host_tag()
    for p in entries:
        m = _TEMP.match(p.name)
        if not m:
            continue
        if m["host"] == host:
            if int(m["pid"]) == os.getpid() or _pid_alive(int(m["pid"])):
                continue
        else:
            with contextlib.suppress(OSError):
                if time.time() - p.lstat().st_mtime < max_age_s_other_host:
                    continue
        with contextlib.suppress(OSError):
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p)
            else:
                p.unlink()
            removed.append(p)
    return removed


# --------------------------------------------------------------------------- manifests
def sha256_file(path) -> str:
    """Hex SHA-256 of a file, read in 1 MiB blocks."""
    return _sha256(Path(path))


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def read_manifest(folder) -> dict | None:
    """The folder's ``manifest.json`` as a dict (None when absent or unreadable)."""
    try:
        data = json.loads((Path(folder) / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def _listed(man: dict | None) -> dict:
    """``{relative name: {"bytes": n, ...}}`` from a manifest (also the older form that
    gave only sizes)."""
    files = (man or {}).get("files") or {}
    out = {}
    for k, v in files.items():
        out[k] = v if isinstance(v, dict) else {"bytes": v}
    return out


def verify_output_set(folder, *, hashes: bool = True) -> tuple[bool, list[str]]:
    """Is ``folder`` a whole output set? ``(True, [])`` when its manifest says complete and
    every listed file is there with the listed size (and SHA-256); else ``(False, why)``."""
    folder = Path(folder)
    man = read_manifest(folder)
    if man is None:
        return False, [f"no readable {MANIFEST}"]
    if man.get("complete") is False:
        return False, [f"{MANIFEST} marks the set incomplete (run {man.get('run')} was "
                       f"replacing it)"]
    problems = []
    for rel, info in _listed(man).items():
        p = folder / rel
        if not p.is_file():
            problems.append(f"{rel}: missing")
        elif "bytes" in info and p.stat().st_size != info["bytes"]:
            problems.append(f"{rel}: {p.stat().st_size} bytes, manifest says {info['bytes']}")
        elif hashes and "sha256" in info and _sha256(p) != info["sha256"]:
            problems.append(f"{rel}: content differs from the manifest")
    return not problems, problems


class OutputSet:
    """Write a set of files and put them in place as one unit.

    Files are written into a staging folder (``path(name)`` gives where); on a clean exit of
    the ``with`` block they are moved into ``folder`` and ``manifest.json`` is written last,
    listing every file with its size and SHA-256 (and ``extra``). While a previous set is
    being replaced its manifest says ``"complete": false``; files of the previous set that
    the new one lacks are removed, and nothing else is touched (files cmtools did not list
    in a manifest stay). A new folder is created by one rename of the staging folder. An
    exception (or Ctrl-C, SIGTERM) inside the block leaves the previous set as it was; a
    SIGKILL leaves a staging folder that :func:`clean_stale` removes on the next run.

    Parameters
    ----------
    folder : path-like
        The output folder.
    option : str
        CLI option that named it (for errors).
    kind : str
        ``manifest.json``'s ``"kind"`` (e.g. ``"cmtools-report"``).
    extra : dict, optional
        More manifest entries (e.g. the input's SHA-256); may be updated before exit.

    Examples
    --------
    >>> with OutputSet(out, kind="cmtools-report") as s:       # doctest: +SKIP
    ...     s.path("report.md").write_text(text)
    ...     fig.savefig(s.path("figures/spectrum.png"))
    """

    def __init__(self, folder, *, option: str = "--output", kind: str = "cmtools-output",
                 extra: dict | None = None):
        self.folder = check_output_dir(folder, option)
        self.kind = kind
        self.extra = dict(extra or {})
        self.stage: Path | None = None
        self.run = f"{temp_tag()}-{int(time.time())}"
        self._fresh = False

    # the staging folder -------------------------------------------------------
    def __enter__(self) -> "OutputSet":
        folder = self.folder
        folder.parent.mkdir(parents=True, exist_ok=True)
        self._fresh = not folder.exists() or (folder.is_dir() and not any(folder.iterdir()))
        base = folder.parent if self._fresh else folder
        clean_stale(base)
        self.stage = Path(tempfile.mkdtemp(prefix=f".{folder.name}.cmtools-{temp_tag()}-",
                                           suffix=".stage", dir=base))
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(self.stage, 0o777 & ~umask)
        return self

    def path(self, rel: str) -> Path:
        """Where to write the file ``rel`` (a relative name such as ``figures/a.png``)."""
        if self.stage is None:
            raise RuntimeError("OutputSet.path: use inside the with block")
        if rel == MANIFEST:
            raise InputError(f"output name: {MANIFEST} is written by OutputSet, got {rel!r}")
        p = _inside(self.stage, rel)
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def _staged(self) -> dict:
        files = {}
        for p in sorted(self.stage.rglob("*")):
            if p.is_file() and not p.is_symlink():
                rel = p.relative_to(self.stage).as_posix()
                if _TEMP.match(p.name):      # an atomic write cut short inside the stage
                    continue
                files[rel] = {"bytes": p.stat().st_size, "sha256": _sha256(p)}
        return files

    def _manifest(self, files: dict, complete: bool) -> str:
        doc = {"kind": self.kind, "complete": complete, "run": self.run,
               "written_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
               "files": files, **self.extra}
        return json.dumps(doc, indent=1, allow_nan=False, default=str) + "\n"

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if exc_type is None:
                self._commit()
        finally:
            if self.stage is not None and self.stage.exists():
                shutil.rmtree(self.stage, ignore_errors=True)

    def _commit(self) -> None:
        files = self._staged()
        folder = self.folder
        if self._fresh:
            atomic_write_text(self.stage / MANIFEST, self._manifest(files, True))
            with contextlib.suppress(FileNotFoundError, OSError):
                folder.rmdir()                 # empty folder (or none): one rename
            try:
                os.replace(self.stage, folder)
                self.stage = None
                return
            except OSError:                    # someone filled the folder meanwhile
                (self.stage / MANIFEST).unlink()
        old = read_manifest(folder)
        old_files = _listed(old)
        # 1. mark the set incomplete before the first file changes
        atomic_write_text(folder / MANIFEST, self._manifest(
            {**old_files, **{k: {"replacing": True} for k in files if k not in old_files}},
            False))
        # 2. move each staged file into place (each one a rename, so each file is whole)
        for rel in files:
            dst = _inside(folder, rel)
            if dst.parent != folder:
                for anc in reversed(dst.relative_to(folder).parents[:-1]):
                    q = folder / anc
                    if q.is_symlink() or (q.exists() and not q.is_dir()):
                        raise InputError(f"output name: {str(q)!r} must be a folder")
                dst.parent.mkdir(parents=True, exist_ok=True)
            if dst.is_dir() and not dst.is_symlink():
                raise InputError(f"output name: {str(dst)!r} must be a file, got a folder")
            os.replace(self.stage / rel, dst)
        # 3. files of the previous set that the new one lacks: only those cmtools listed
        for rel in old_files:
            if rel in files or rel == MANIFEST:
                continue
            with contextlib.suppress(InputError, OSError):
                p = _inside(folder, rel)
                if p.is_file() and not p.is_symlink():
                    p.unlink()
                    with contextlib.suppress(OSError):
                        if p.parent != folder and not any(p.parent.iterdir()):
                            p.parent.rmdir()
        # 4. the manifest last: the set is whole
        atomic_write_text(folder / MANIFEST, self._manifest(files, True))


# --------------------------------------------------------------------------- lock
class _Lock:
    def __init__(self, path: Path, stale_owner: dict | None, waited_s: float):
        self.path = path
        self.stale_owner = stale_owner
        self.waited_s = waited_s


def _read_owner(path: Path) -> dict | None:
    with contextlib.suppress(OSError, ValueError):
        data = json.loads(path.read_text(encoding="utf-8") or "null")
        if isinstance(data, dict):
            return data
    return None


@contextlib.contextmanager
def folder_lock(folder, *, name: str = ".cmtools.lock",
                on_wait: Callable[[str], None] | None = None,
                poll_s: float = 0.2) -> Iterator[_Lock]:
    """Hold an exclusive lock on ``folder`` for the duration of the block.

    The lock is ``folder/.cmtools.lock`` locked with ``fcntl.flock`` (released by the kernel
    when its owner dies, however it dies) and holding its owner's host, pid and start time.
    A second run waits (``on_wait`` is called once with a line naming the owner) and goes on
    when the first ends. A lock file whose recorded owner is dead is stale: it is taken over
    and the yielded object's ``stale_owner`` says whose it was.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    t0 = time.monotonic()
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows: exclusive create with owner check
        fcntl = None
    if fcntl is None:  # pragma: no cover
        while True:
            try:
                fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
                break
            except FileExistsError:
                owner = _read_owner(path) or {}
                if not _pid_alive(int(owner.get("pid", 0))):
                    with contextlib.suppress(OSError):
                        path.unlink()
                    continue
                time.sleep(poll_s)
        stale = None
    else:
        fd = os.open(path, os.O_CREAT | os.O_RDWR, 0o644)
        told = False
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if not told and on_wait is not None:
                    owner = _read_owner(path) or {}
                    on_wait(f"waiting for the run that holds {path} (pid {owner.get('pid')} "
                            f"on {owner.get('host')}, since {owner.get('started_utc')})")
                    told = True
                time.sleep(poll_s)
        prev = _read_owner(path)
        stale = prev if prev and prev.get("pid") != os.getpid() else None
    me = {"pid": os.getpid(), "host": socket.gethostname(),
          "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    os.ftruncate(fd, 0)
    os.pwrite(fd, (json.dumps(me) + "\n").encode("utf-8"), 0)
    try:
        yield _Lock(path, stale, time.monotonic() - t0)
    finally:
        with contextlib.suppress(OSError):
            os.ftruncate(fd, 0)     # released cleanly: no owner recorded
        if fcntl is None:  # pragma: no cover
            os.close(fd)
            with contextlib.suppress(OSError):
                path.unlink()
        else:
            os.close(fd)            # closing releases the flock
