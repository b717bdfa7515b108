"""JSON helpers for the report (private): tables and numpy values to strict JSON."""

from __future__ import annotations

import hashlib

from cmtools._json import clean, frame_rows

__all__ = ["clean", "frame_rows", "sha256_file", "slug"]


def sha256_file(path, chunk: int = 1 << 20) -> str:
    """SHA-256 hex digest of a file, read in chunks."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while True:
            b = f.read(chunk)
            if not b:
                break
            h.update(b)
    return h.hexdigest()


def slug(text: str) -> str:
    """File-name-safe version of a channel name (``gear3/acceleration/y`` -> ``gear3_acceleration_y``)."""
    out = "".join(c if c.isalnum() or c in "-_." else "_" for c in text)
    return out.strip("._") or "x"
