"""cmtools: condition monitoring of wind-turbine drivetrains.

Describe a drivetrain (or load a shipped preset), compute its kinematic frequencies, modes
and Campbell diagram, simulate records with a ground truth, identify the frequencies in a
record and write automated frequency reports.
"""

__version__ = "0.1.0"
