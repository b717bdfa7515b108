"""Checks done before any work: sizes, memory, finite numbers in range, text, nesting.

Every command checks its arguments, descriptions and record headers with these helpers
*before* it computes or allocates anything, so bad input is refused within a second with one
line (``option: must be ..., got X``, an :class:`~cmtools.errors.InputError`) and a deliberate
big run is refused unless the user confirms it (``--yes``).

Public API::

    LIMITS                                   the documented limits (a frozen dataclass)
    check_number(value, option, ...)         finite, in a range, optionally an integer
    check_allocation(n_bytes, option, ...)   against LIMITS.memory_bytes and the free memory
    check_run_time(seconds, option, ...)     against LIMITS.run_time_s (``--yes`` lifts it)
    available_memory_bytes()                 MemAvailable (Linux) or physical memory
    decode_text(data, field)                 UTF-8 text or a one-line error
    check_nesting(obj, field, max_depth)     nested dicts/lists no deeper than the limit
    library_messages()                       context manager: warnings and log records of
                                             libraries go into the one error line
    handle_sigterm()                         SIGTERM raises :class:`Terminated`, like Ctrl-C
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import signal
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from cmtools.errors import InputError, field_error

__all__ = ["LIMITS", "Limits", "check_number", "check_allocation", "check_run_time",
           "available_memory_bytes", "decode_text", "check_nesting", "library_messages",
           "handle_sigterm", "Terminated", "format_bytes", "format_seconds",
           "text_nesting_depth"]


@dataclass(frozen=True)
class Limits:
    """The limits every command checks before it works (documented in CONTRIBUTING.md).

    Attributes
    ----------
    memory_bytes : int
        Largest array set a command allocates without ``--yes`` (record data, simulator
        output), bytes. Beyond the machine's free memory nothing runs, ``--yes`` or not.
    run_time_s : float
        Longest estimated run time without ``--yes``, s.
    sidebands : int
        Largest sideband order of a frequency table or Campbell diagram.
    table_rows : int
        Largest number of rows of a kinematic table (lines x speeds).
    text_bytes : int
        Largest description file (TOML) read, bytes.
    nesting : int
        Deepest nesting of tables/arrays in a description.
    teeth : int
        Largest number of teeth of a gear (and of rolling elements of a bearing).
    """

    memory_bytes: int = 2 * 1024**3
    run_time_s: float = 600.0
    sidebands: int = 1000
    table_rows: int = 2_000_000
    text_bytes: int = 1024**2
    nesting: int = 32
    teeth: int = 10_000


#: the limits in force
LIMITS = Limits()


class Terminated(KeyboardInterrupt):
    """Raised in the main thread on SIGTERM (as KeyboardInterrupt is on SIGINT)."""

    signum = signal.SIGTERM


def format_bytes(n: float) -> str:
    """``"1.5 GiB"`` style text for a byte count."""
    for unit in ("B", "kiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} PiB"  # pragma: no cover


def format_seconds(s: float) -> str:
    """``"16 h"`` style text for a duration in s."""
    if s < 120:
        return f"{s:.0f} s"
    if s < 7200:
        return f"{s / 60:.0f} min"
    if s < 2 * 86400:
        return f"{s / 3600:.1f} h"
    return f"{s / 86400:.1f} days"


def check_number(value, option: str, *, low: float | None = None, high: float | None = None,
                 low_open: bool = False, high_open: bool = False, integer: bool = False,
                 unit: str = "", allow_none: bool = False):
    """Return ``value`` as float (or int) when it is finite and in range, else raise.

    Parameters
    ----------
    value : object
        What the user gave.
    option : str
        The name the user knows it by (the CLI option ``--fs``, or the TOML field
        ``stages[1].gear``); it starts the error line.
    low, high : float, optional
        Allowed range; ``low_open``/``high_open`` exclude the bound.
    integer : bool
        Must be an integer (bool is refused).
    unit : str
        Unit shown in the message, e.g. ``"Hz"``.
    allow_none : bool
        None passes through.
    """
    if value is None and allow_none:
        return None
    kind = "an integer" if integer else "a finite number"
    if low is not None or high is not None:
        lo = "" if low is None else ("(" if low_open else "[") + f"{low:g}"
        hi = "" if high is None else f"{high:g}" + (")" if high_open else "]")
        if low is not None and high is not None:
            kind += f" in {lo}, {hi}"
        elif low is not None:
            kind += (" > " if low_open else " >= ") + f"{low:g}"
        else:
            kind += (" < " if high_open else " <= ") + f"{high:g}"
    if unit:
        kind += f" {unit}"
    if isinstance(value, bool):
        raise field_error(option, f"must be {kind}", value)
    if integer:
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if not isinstance(value, int) and not (hasattr(value, "__index__")
                                               and not isinstance(value, float)):
            raise field_error(option, f"must be {kind}", value)
        value = int(value)
    else:
        try:
            value = float(value)
        except (TypeError, ValueError, OverflowError):
            raise field_error(option, f"must be {kind}", value) from None
        if not math.isfinite(value):
            raise field_error(option, f"must be {kind}", value)
    if low is not None and (value < low or (low_open and value == low)):
        raise field_error(option, f"must be {kind}", value)
    if high is not None and (value > high or (high_open and value == high)):
        raise field_error(option, f"must be {kind}", value)
    return value


def available_memory_bytes() -> int:
    """Memory a new allocation can use now, bytes (``MemAvailable`` on Linux, the cgroup
    limit when lower, else the physical memory)."""
    avail = None
    with contextlib.suppress(OSError, ValueError):
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    avail = int(line.split()[1]) * 1024
                    break
    if avail is None:
        try:
            avail = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
        except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
            avail = 8 * 1024**3
    for p in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        with contextlib.suppress(OSError, ValueError):
            text = Path(p).read_text(encoding="ascii").strip()
            if text.isdigit():
                used = 0
                with contextlib.suppress(OSError, ValueError):
                    cur = p.replace("memory.max", "memory.current").replace(
                        "limit_in_bytes", "usage_in_bytes")
                    used = int(Path(cur).read_text(encoding="ascii").strip())
                avail = min(avail, max(int(text) - used, 0))
    return int(avail)


def check_allocation(n_bytes: float, option: str, what: str, *, yes: bool = False,
                     value=None, limit: int | None = None) -> None:
    """Refuse an allocation larger than the limit (unless ``yes``) or the free memory.

    Parameters
    ----------
    n_bytes : float
        Estimated bytes of what the command would hold in memory.
    option : str
        The option (or field) that sets the size, e.g. ``"--duration"``.
    what : str
        What would be allocated, e.g. ``"the record (45 channels x 1e8 samples)"``.
    yes : bool
        The user confirmed a big run (``--yes``): only the free memory limits it.
    value : object, optional
        The option's value for the message.
    limit : int, optional
        Default :attr:`LIMITS.memory_bytes`.
    """
    limit = LIMITS.memory_bytes if limit is None else limit
    shown = "" if value is None else f", got {value!r}"
    if not math.isfinite(n_bytes):
        raise InputError(f"{option}: must give a finite size, {what} would be unbounded{shown}")
    free = available_memory_bytes()
    if n_bytes > 0.8 * free:
        raise InputError(f"{option}: must keep {what} within the free memory "
                         f"({format_bytes(0.8 * free)} usable), needs {format_bytes(n_bytes)}"
                         f"{shown}")
    if n_bytes > limit and not yes:
        raise InputError(f"{option}: must keep {what} under {format_bytes(limit)} without "
                         f"--yes, needs {format_bytes(n_bytes)}{shown}")


def check_run_time(seconds: float, option: str, what: str, *, yes: bool = False,
                   value=None, limit: float | None = None) -> None:
    """Refuse a run estimated to take longer than ``limit`` (default
    :attr:`LIMITS.run_time_s`) unless the user passed ``--yes``."""
    limit = LIMITS.run_time_s if limit is None else limit
    if seconds > limit and not yes:
        shown = "" if value is None else f", got {value!r}"
        raise InputError(f"{option}: must keep {what} under {format_seconds(limit)} without "
                         f"--yes (estimated {format_seconds(seconds)}){shown}")


def decode_text(data: bytes, field: str, *, limit: int | None = None) -> str:
    """Decode UTF-8 text (a description file) or raise one line naming the byte offset."""
    limit = LIMITS.text_bytes if limit is None else limit
    if len(data) > limit:
        raise InputError(f"{field}: must be a text file under {format_bytes(limit)}, got "
                         f"{format_bytes(len(data))}")
    if b"\x00" in data:
        at = data.index(b"\x00")
        raise InputError(f"{field}: must be UTF-8 text, got binary data (a NUL byte at offset "
                         f"{at})")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"{field}: must be UTF-8 text, got byte 0x{data[exc.start]:02x} at "
                         f"offset {exc.start} (save the file as UTF-8)") from None


def check_nesting(obj, field: str, max_depth: int | None = None) -> None:
    """Refuse dicts/lists nested deeper than ``max_depth`` (default :attr:`LIMITS.nesting`)."""
    max_depth = LIMITS.nesting if max_depth is None else max_depth
    stack = [(obj, 0)]
    while stack:
        o, d = stack.pop()
        if d > max_depth:
            raise InputError(f"{field}: must nest tables and arrays at most {max_depth} "
                             f"deep, got deeper")
        if isinstance(o, dict):
            stack += [(v, d + 1) for v in o.values()]
        elif isinstance(o, list):
            stack += [(v, d + 1) for v in o]


def text_nesting_depth(text: str) -> int:
    """Deepest ``[``/``{`` nesting of TOML text outside strings and comments: a cheap
    pre-check before a recursive parser sees the text."""
    depth = best = 0
    quote = None
    comment = False
    escaped = False
    for ch in text:
        if comment:
            comment = ch != "\n"
        elif quote:
            if escaped:
                escaped = False
            elif ch == "\\" and quote == '"':
                escaped = True
            elif ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            comment = True
        elif ch in "[{":
            depth += 1
            best = max(best, depth)
        elif ch in "]}":
            depth = max(depth - 1, 0)
    return best


class _Collector(logging.Handler):
    def __init__(self):
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record):
        with contextlib.suppress(Exception):
            self.messages.append(record.getMessage())


@contextlib.contextmanager
def library_messages() -> Iterator[list[str]]:
    """Capture library warnings and WARNING log records; an InputError raised inside gets
    the first of them appended to its one line (so a garbage file gives one line, not
    library noise then the error). Yields a list that holds the captured messages after
    a clean exit (the caller shows them as warnings)."""
    handler = _Collector()
    root = logging.getLogger()
    root.addHandler(handler)
    with warnings.catch_warnings(record=True) as caught:
        try:
            yield handler.messages
        except InputError as exc:
            msgs = [" ".join(str(w.message).split()) for w in caught] + handler.messages
            msgs = [m for m in msgs if m]
            if msgs and "library said" not in str(exc) and msgs[0][:40] not in str(exc):
                first = msgs[0] if len(msgs[0]) < 160 else msgs[0][:157] + "..."
                raise InputError(f"{exc} (library said: {first})") from None
            raise
        finally:
            root.removeHandler(handler)
        handler.messages[:0] = [" ".join(str(w.message).split()) for w in caught]


def _raise_terminated(signum, frame):
    raise Terminated()


def handle_sigterm():
    """SIGTERM (sent by ``timeout``, systemd, cluster schedulers) raises :class:`Terminated`
    (a KeyboardInterrupt) in the main thread, so it is cleaned up like Ctrl-C. Call from the
    main thread only (elsewhere a no-op). Returns the previous handler (restore it with
    ``signal.signal(signal.SIGTERM, previous)``), or None."""
    with contextlib.suppress(ValueError, AttributeError):
        return signal.signal(signal.SIGTERM, _raise_terminated)
    return None
