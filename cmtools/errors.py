"""Errors raised for bad user input.

Every user-facing problem (a bad drivetrain description, a bad speed, an unknown channel)
raises :class:`InputError` with one line that names the field, the value and what is
allowed, e.g. ``stages[1].pinion: must be a positive integer, got 0``. The CLI prints that
line on stderr and exits with status 2.
"""

from __future__ import annotations

__all__ = ["InputError", "field_error"]


class InputError(ValueError):
    """Bad user input: the message is one line naming the field, the value and what is allowed."""


def field_error(field: str, requirement: str, value: object) -> InputError:
    """Build an :class:`InputError` of the form ``field: requirement, got value``.

    Parameters
    ----------
    field : str
        Dotted path of the offending field, e.g. ``"stages[1].pinion"``.
    requirement : str
        What is allowed, e.g. ``"must be a positive integer"``.
    value : object
        The value that was given; shown with ``repr``.
    """
    return InputError(f"{field}: {requirement}, got {value!r}")
