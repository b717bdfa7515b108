"""Wind at the hub and aerodynamic rotor torque (seed 003, Srikanth & Sekhar 2016, eqs 1-13).

Public API::

    WindSpec(...), WindSpec.srikanth2016()           settings (Table 1 defaults)
    wind_speed(spec, t, seed) -> WindResult          mean + ramp + gust + filtered turbulence
    von_karman_psd, kaimal_psd, shinozuka            spectra (one-sided) and synthesis
    ramp, gust                                       deterministic components
    spatial_filter_response, rotational_sampling_response   discretised H1, H2
    aero_torque(u, rotor_speed_rpm, radius_m=...) -> AeroTorque
    cp_empirical, CpTable                            power coefficient
"""

from cmtools.wind._deterministic import gust, ramp
from cmtools.wind._filters import (rotational_sampling_ba, rotational_sampling_response,
                                   spatial_filter_ba, spatial_filter_response)
from cmtools.wind._spec import WindSpec
from cmtools.wind._spectra import kaimal_psd, shinozuka, turbulence_psd, von_karman_psd
from cmtools.wind._wind import WindResult, time_grid, wind_speed
from cmtools.wind.aero import (MPH_SCALE, AeroTorque, CpTable, CpWarning, aero_torque,
                               cp_empirical, tip_speed_ratio)

__all__ = ["WindSpec", "WindResult", "wind_speed", "time_grid", "von_karman_psd",
           "kaimal_psd", "turbulence_psd", "shinozuka", "ramp", "gust",
           "spatial_filter_ba", "rotational_sampling_ba", "spatial_filter_response",
           "rotational_sampling_response", "aero_torque", "AeroTorque", "cp_empirical",
           "CpTable", "CpWarning", "tip_speed_ratio", "MPH_SCALE"]
