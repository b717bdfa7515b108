"""The shared checks (cmtools.guard) and output helpers (cmtools.outputs)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from cmtools.errors import InputError
from cmtools.guard import (LIMITS, Terminated, check_allocation, check_nesting, check_number,
                           check_run_time, decode_text, handle_sigterm, library_messages,
                           text_nesting_depth)
from cmtools.outputs import (MANIFEST, OutputSet, check_output_dir, check_output_file,
                             clean_stale, folder_lock, safe_stem, verify_output_set)


# ----------------------------------------------------------------------------- guard
@pytest.mark.parametrize("value, kw, ok", [
    (1.0, dict(low=0, low_open=True), True),
    (0.0, dict(low=0, low_open=True), False),
    (float("nan"), {}, False),
    (float("inf"), {}, False),
    ("3", {}, True),
    (True, {}, False),
    (2.5, dict(integer=True), False),
    (7, dict(low=0, high=1), False),
    (1, dict(low=0, high=1), True),
])
def test_check_number(value, kw, ok):
    if ok:
        check_number(value, "--x", **kw)
    else:
        with pytest.raises(InputError, match=r"^--x: must be (a finite number|an integer)"):
            check_number(value, "--x", **kw)


def test_check_allocation_limit_yes_and_free_memory():
    check_allocation(LIMITS.memory_bytes // 2, "--n", "the array")
    with pytest.raises(InputError, match=r"^--n: must keep the array under 2 GiB without --yes"):
        check_allocation(LIMITS.memory_bytes * 1.5, "--n", "the array", limit=LIMITS.memory_bytes)
    check_allocation(1.5 * 2**20, "--n", "the array", yes=True, limit=2**20)   # --yes: fits
    with pytest.raises(InputError, match="within the free memory"):
        check_allocation(1e18, "--n", "the array", yes=True)   # 1 EB: --yes does not help


def test_check_run_time_needs_yes():
    check_run_time(10, "--duration", "the run")
    with pytest.raises(InputError, match=r"^--duration: must keep the run under 10 min without "
                                         r"--yes \(estimated 16\.7 h\)"):
        check_run_time(60000, "--duration", "the run")
    check_run_time(60000, "--duration", "the run", yes=True)


def test_decode_text_latin1_and_binary():
    assert decode_text("name = 'é'".encode(), "f") == "name = 'é'"
    with pytest.raises(InputError, match=r"^f: must be UTF-8 text, got byte 0xe9 at offset 8"):
        decode_text("name = 'é'".encode("latin-1"), "f")
    with pytest.raises(InputError, match="binary data"):
        decode_text(b"\x89PNG\r\n\x1a\n\x00\x00", "f")


def test_nesting_depth_ignores_strings_and_comments():
    assert text_nesting_depth('a = [[1, [2]]]  # [[[[[[\nb = "[[[["\n[x]\n') == 3
    assert text_nesting_depth("a = " + "[" * 5000 + "]" * 5000) == 5000
    check_nesting({"a": [[1]]}, "f")
    deep: list = []
    cur = deep
    for _ in range(LIMITS.nesting + 2):
        cur.append([])
        cur = cur[0]
    with pytest.raises(InputError, match=r"^f: must nest"):
        check_nesting({"a": deep}, "f")


def test_library_messages_go_into_the_error_line():
    import logging
    import warnings

    with pytest.raises(InputError) as e:
        with library_messages():
            warnings.warn("segment header is corrupt")
            raise InputError("path: must be a TDMS file, got 'x'")
    assert str(e.value) == ("path: must be a TDMS file, got 'x' (library said: segment header "
                            "is corrupt)")
    with library_messages() as msgs:
        logging.getLogger("some.library").warning("odd %s", "thing")
    assert msgs == ["odd thing"]


def test_sigterm_raises_terminated_like_ctrl_c():
    old = signal.getsignal(signal.SIGTERM)
    try:
        handle_sigterm()
        with pytest.raises(KeyboardInterrupt) as e:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)
        assert isinstance(e.value, Terminated)
    finally:
        signal.signal(signal.SIGTERM, old)


# ----------------------------------------------------------------------------- paths
def _refusals(ro) -> list[str]:
    """The error lines of both checks on the read-only folder ``ro`` ('' when accepted)."""
    out = []
    for check, target in ((check_output_file, ro / "x.h5"), (check_output_dir, ro)):
        try:
            check(target)
            out.append("")
        except InputError as e:
            out.append(str(e))
    return out


@pytest.mark.skipif(not hasattr(os, "geteuid"), reason="POSIX permissions")
def test_read_only_folder_is_refused():
    """A folder without write permission is refused before any work. Root may write
    anywhere, so as root the checks run in a forked child that has dropped to the
    unprivileged user 'nobody' (65534), for whom the folder is read-only."""
    import shutil
    import tempfile

    base = Path(tempfile.mkdtemp(prefix="cmtools-ro-"))    # /tmp: reachable for 'nobody'
    base.chmod(0o755)
    ro = base / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        if os.geteuid() != 0:
            lines = _refusals(ro)
        else:
            r, w = os.pipe()
            pid = os.fork()
            if pid == 0:                                     # child: drop root, check, report
                try:
                    os.close(r)
                    os.setgid(65534)
                    os.setuid(65534)
                    os.write(w, json.dumps(_refusals(ro)).encode())
                finally:
                    os._exit(0)
            os.close(w)
            with os.fdopen(r) as f:
                text = f.read()
            os.waitpid(pid, 0)
            lines = json.loads(text)
        assert lines[0].startswith("--output: must be in a writable folder"), lines
        assert lines[1].startswith("--output: must be a writable folder"), lines
    finally:
        ro.chmod(0o755)
        shutil.rmtree(base)


@pytest.mark.parametrize("name", ["..", "...", ".", "", "/", "a/../../b", "<script>", "a\\b",
                                  "..\\..", "名前/チャンネル", "x\x00y", "CON", " . "])
def test_safe_stem_stays_inside(tmp_path, name):
    stem = safe_stem(name)
    assert stem and not stem.startswith(".") and "/" not in stem and "\\" not in stem
    assert "\x00" not in stem and "<" not in stem
    assert (tmp_path / stem).resolve().parent == tmp_path.resolve()


def test_safe_stem_distinct_names_never_collide():
    names = ["gear3/acceleration/y", "gear3_acceleration_y", "gear3.acceleration.y",
             "Gear3_acceleration_y", "..", "...", "", "a" * 300, "a" * 301]
    taken: set[str] = set()
    stems = [safe_stem(n, taken) for n in names]
    assert len({s.casefold() for s in stems}) == len(names)
    assert safe_stem("plain-name_1.0") == "plain-name_1.0"      # a safe name is kept
    assert all(len(s.encode()) <= 96 + 9 for s in stems)


# ----------------------------------------------------------------------------- output sets
def _write_set(folder, files: dict, *, fail=False):
    with OutputSet(folder, kind="test") as s:
        for rel, text in files.items():
            s.path(rel).write_text(text)
        if fail:
            raise RuntimeError("boom")


def test_output_set_fresh_replace_and_failure(tmp_path):
    out = tmp_path / "rep"
    _write_set(out, {"a.txt": "1", "figures/x.png": "x1", "figures/y.png": "y1"})
    assert verify_output_set(out) == (True, [])
    man = json.loads((out / MANIFEST).read_text())
    assert man["complete"] is True and set(man["files"]) == {"a.txt", "figures/x.png",
                                                               "figures/y.png"}
    (out / "figures" / "mine.txt").write_text("the user's")      # not cmtools'
    (out / "record.h5").write_text("the user's record")
    _write_set(out, {"a.txt": "2", "figures/x.png": "x2"})
    assert verify_output_set(out) == (True, [])
    assert (out / "a.txt").read_text() == "2"
    assert not (out / "figures" / "y.png").exists()              # old cmtools file: removed
    assert (out / "figures" / "mine.txt").read_text() == "the user's"
    assert (out / "record.h5").read_text() == "the user's record"
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    with pytest.raises(RuntimeError):
        _write_set(out, {"a.txt": "3"}, fail=True)
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    assert not [p for p in tmp_path.rglob(".*cmtools-*")]        # no staging left


def test_output_set_refuses_names_outside(tmp_path):
    with pytest.raises(InputError, match="relative path inside the output folder"):
        _write_set(tmp_path / "o", {"../evil.txt": "x"})
    with pytest.raises(InputError):
        _write_set(tmp_path / "o", {"/etc/evil": "x"})
    assert not (tmp_path / "evil.txt").exists() and not (tmp_path / "o").exists()


def test_verify_detects_a_mixed_set(tmp_path):
    out = tmp_path / "rep"
    _write_set(out, {"a.txt": "1", "b.txt": "1"})
    (out / "b.txt").write_text("2")                              # a file from another run
    ok, why = verify_output_set(out)
    assert not ok and why == ["b.txt: content differs from the manifest"]


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_clean_stale_removes_only_dead_runs(tmp_path):
    from cmtools._atomic import temp_tag

    host = temp_tag().split("-")[0]
    dead, alive = _dead_pid(), os.getppid()
    stale_file = tmp_path / f".report.json.cmtools-{host}-{dead}-abc.json.part"
    stale_dir = tmp_path / f".rep.cmtools-{host}-{dead}-abc.stage"
    live = tmp_path / f".report.json.cmtools-{host}-{alive}-abc.json.part"
    mine = tmp_path / f".x.cmtools-{host}-{os.getpid()}-abc.part"
    user = tmp_path / ".hidden.part"
    for p in (stale_file, live, mine, user):
        p.write_text("x")
    stale_dir.mkdir()
    (stale_dir / "report.md").write_text("half")
    removed = clean_stale(tmp_path)
    assert sorted(removed) == sorted([stale_file, stale_dir])
    assert live.exists() and mine.exists() and user.exists()


LOCK_HOLDER = textwrap.dedent("""
    import pathlib, sys, time
    from cmtools.outputs import folder_lock
    with folder_lock(sys.argv[1]):
        print("locked", flush=True)
        time.sleep(float(sys.argv[2]))
        (pathlib.Path(sys.argv[1]) / "released").write_text("")
""")


def test_folder_lock_serialises_and_recognises_a_stale_owner(tmp_path):
    p = subprocess.Popen([sys.executable, "-c", LOCK_HOLDER, str(tmp_path), "1.5"],
                         stdout=subprocess.PIPE, text=True, cwd=Path(__file__).parents[1])
    assert p.stdout.readline().strip() == "locked"
    waited = []
    with folder_lock(tmp_path, on_wait=waited.append, poll_s=0.05) as lock:
        assert (tmp_path / "released").exists()      # we got it only after the holder ended
        assert lock.stale_owner is None              # it released the lock cleanly
    assert len(waited) == 1 and f"pid {p.pid}" in waited[0]
    p.wait()
    # a holder killed with SIGKILL: its pid stays in the file, the next run takes over
    p = subprocess.Popen([sys.executable, "-c", LOCK_HOLDER, str(tmp_path), "60"],
                         stdout=subprocess.PIPE, text=True, cwd=Path(__file__).parents[1])
    assert p.stdout.readline().strip() == "locked"
    p.kill()
    p.wait()
    with folder_lock(tmp_path) as lock:
        assert lock.stale_owner["pid"] == p.pid


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_a_zombie_owner_counts_as_dead():
    """A killed batch's pool worker can stay a zombie (dead, not reaped by its new parent):
    it answers signal 0, so its staging folder looked owned by a live process and the next
    batch left it (1 CI failure in 3 runs); /proc says 'Z', and it writes nothing more."""
    import time

    from cmtools.outputs import _pid_alive

    pid = os.fork()
    if pid == 0:
        os._exit(0)
    try:
        for _ in range(100):                       # until the child has exited
            if Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0] == "Z":
                break
            time.sleep(0.01)
        assert not _pid_alive(pid)
        assert _pid_alive(os.getpid())
    finally:
        os.waitpid(pid, 0)
    assert not _pid_alive(pid)
