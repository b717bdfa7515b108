"""Adapter from :mod:`cmtools.dynamics` to the screening protocol (a drivetrain's own modes)."""

from __future__ import annotations

from cmtools.errors import InputError

__all__ = ["model_modes", "MODELS"]

#: dynamic models :func:`model_modes` can build
MODELS = ("torsional-lateral", "torsional")


def model_modes(drivetrain, model: str | None = None):
    """Modal result of the drivetrain's own dynamic model (:func:`cmtools.dynamics.modes`).

    Parameters
    ----------
    drivetrain : Drivetrain
    model : {"torsional-lateral", "torsional"}, optional
        Default: a published set marked ``screening_default`` (no mode shapes); else the
        torsional-lateral model (seed 003 style, planets lumped in phase) when the
        description has what it needs, else the torsional model, else the first published
        natural-frequency set of the description (no mode shapes).

    Returns
    -------
    cmtools.dynamics.ModalResult or NaturalFrequencySet

    Raises
    ------
    InputError
        Unknown model, or a description without the physical parameters a model needs (then
        give natural frequencies instead).
    """
    if model is not None and model not in MODELS:
        raise InputError(f"model: must be one of {', '.join(MODELS)}, got {model!r}")
    try:
        from cmtools.dynamics import modes, torsional_lateral_model, torsional_model
    except ImportError:
        raise InputError("natural_frequencies: must be given (cmtools.dynamics is not "
                         "available in this installation), got None") from None
    if model is None:
        for s in drivetrain.natural_frequencies:
            if s.screening_default:
                return s
    builders = {"torsional-lateral": torsional_lateral_model, "torsional": torsional_model}
    order = [model] if model else list(MODELS)
    errors = []
    for name in order:
        try:
            return modes(builders[name](drivetrain))
        except InputError as exc:
            errors.append(str(exc))
    if drivetrain.natural_frequencies and model is None:
        return drivetrain.natural_frequency_set()
    raise InputError(f"natural_frequencies: must be given, the drivetrain has no buildable "
                     f"dynamic model ({errors[-1]})")
