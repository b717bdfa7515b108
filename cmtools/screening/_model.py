"""Adapter from :mod:`cmtools.dynamics` to the screening protocol (a drivetrain's own modes)."""

from __future__ import annotations

from cmtools.errors import InputError

__all__ = ["model_modes"]


def model_modes(drivetrain, model: str | None = None):
    """The modes of the drivetrain's dynamic model, as a :class:`ModeSet`.

    Parameters
    ----------
    drivetrain : Drivetrain
    model : str, optional
        Name of the dynamic model (see :mod:`cmtools.dynamics`); default: its default model.
    """
    try:
        import cmtools.dynamics as dyn
    except ImportError:
        raise InputError("--natural-frequencies: must be given (cmtools.dynamics is not "
                         "available in this installation), got none") from None
    raise InputError("--natural-frequencies: must be given (no adapter to cmtools.dynamics "
                     "yet), got none")
