"""Simulator numerics: mesh stiffness waveforms and the Newmark-beta integrator.

Public API::

    MeshStiffness, rectangular_mesh_stiffness, fourier_mesh_stiffness, planet_mesh_phases
    TimeVaryingMesh, Output, integrate(...) -> NewmarkResult, newmark_dense(...)
    propose_time_step(...) -> TimeStepChoice
    StreamingDecimator                         zero-phase block anti-alias decimation
    simulate(drivetrain, duration_s, fs_hz, seed, wind=WindSpec, ..., excitation=Excitation,
             sensors="cms" | [Sensor]) -> Record
    ground_truth(...) -> DataFrame             simulate's ground truth (its inputs), no run
    Excitation                                 broadband sources (TE, bearing noise, wind)
    Sensor, cms_layout                         housing accelerometers (measurement chain)
    Fault, FAULT_KINDS                         seeded gear, bearing and shaft faults
    ramp_profile, step_profile                 prescribed speed profiles (speed_profile=)
    TorqueSchedule, torque_ramp                generator-torque control (generator_torque=)
    simulate_fleet(drivetrain, out_dir, ...) -> FleetResult   records per turbine
"""

from cmtools.simulation._decimate import StreamingDecimator
from cmtools.simulation.mesh_stiffness import (MeshStiffness, fourier_mesh_stiffness,
                                               planet_mesh_phases,
                                               rectangular_mesh_stiffness)
from cmtools.simulation.newmark import (NewmarkResult, Output, TimeStepChoice,
                                        TimeVaryingMesh, integrate, kernel_compile_seconds,
                                        newmark_dense, propose_time_step)
from cmtools.simulation._simulate import SimulationWarning, ground_truth, simulate
from cmtools.simulation.excitation import Excitation
from cmtools.simulation.faults import FAULT_KINDS, Fault
from cmtools.simulation.speed import TorqueSchedule, ramp_profile, step_profile, torque_ramp
from cmtools.simulation.fleet import FleetResult, simulate_fleet
from cmtools.simulation.sensors import Sensor, cms_layout

__all__ = ["MeshStiffness", "rectangular_mesh_stiffness", "fourier_mesh_stiffness",
           "planet_mesh_phases", "TimeVaryingMesh", "Output", "NewmarkResult", "integrate",
           "newmark_dense", "TimeStepChoice", "propose_time_step", "StreamingDecimator",
           "kernel_compile_seconds", "simulate", "ground_truth", "SimulationWarning",
           "Excitation", "Sensor", "cms_layout", "Fault", "FAULT_KINDS", "ramp_profile",
           "step_profile", "TorqueSchedule", "torque_ramp", "simulate_fleet", "FleetResult"]
