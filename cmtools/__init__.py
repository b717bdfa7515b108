"""cmtools: condition monitoring of wind-turbine drivetrains.

Describe a drivetrain (or load a shipped preset), compute its kinematic frequencies, modes
and Campbell diagram, simulate records with a ground truth, identify the frequencies in a
record and write automated frequency reports.
"""

__version__ = "0.1.0"

#: subpackages and modules ``import cmtools`` gives lazily (``cmtools.records`` imports
#: ``cmtools.records`` on first use, so ``import cmtools`` stays fast)
_SUBMODULES = ("analysis", "batch", "datasets", "drivetrain", "dynamics", "errors", "guard",
               "indicators", "kinematics", "oma", "outputs", "provenance", "records", "report",
               "screening", "simulation", "wind")


def __getattr__(name: str):
    if name in _SUBMODULES:
        import importlib

        try:
            return importlib.import_module(f"cmtools.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"cmtools.{name}":
                raise
    raise AttributeError(f"module 'cmtools' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_SUBMODULES))
