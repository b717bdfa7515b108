"""Shaft name resolution: canonical keys, the ``generator`` alias and display names."""

from __future__ import annotations

from cmtools.errors import InputError

__all__ = ["canonical_key", "resolve_shaft"]


def canonical_key(shafts, name: str) -> str:
    """Canonical key (``rotor``, ``shaft1`` ...) of a shaft given by key, alias or display name."""
    keys = [s.key for s in shafts]
    if name in keys:
        return name
    if name == "generator":
        return keys[-1]
    for s in shafts:
        if s.name == name:
            return s.key
    names = sorted(set(keys) | {s.name for s in shafts} | {"generator"})
    raise InputError(f"shaft: unknown shaft {name!r}; shafts are {', '.join(names)}")


def resolve_shaft(drivetrain, name: str) -> str:
    """Canonical key of ``name`` in ``drivetrain``."""
    return canonical_key(drivetrain.shafts, name)
