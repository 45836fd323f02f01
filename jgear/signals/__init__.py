"""Vibration signal processing as pure JAX functions (issue #5, first part): spectra, time-synchronous averaging,
the regular / residual / difference signals, the Hilbert envelope and the condition indicators. The same functions
process simulated and measured records; all work under jit and vmap."""

from ._indicators import (
    crest_factor as crest_factor,
    energy_ratio as energy_ratio,
    fm0 as fm0,
    fm4 as fm4,
    indicators as indicators,
    kurtosis as kurtosis,
    m6a as m6a,
    m8a as m8a,
    na4 as na4,
    nb4 as nb4,
    peak as peak,
    rms as rms,
    sideband_level as sideband_level,
    sideband_level_factor as sideband_level_factor,
    sideband_table as sideband_table,
)
from ._acquisition import acquisition_filter as acquisition_filter, decimate as decimate, decimation_filter as decimation_filter
from ._spectrum import (
    amplitude_spectrum as amplitude_spectrum,
    band_pass as band_pass,
    envelope as envelope,
    envelope_spectrum as envelope_spectrum,
    welch_psd as welch_psd,
)
from ._tsa import (
    angle_from_tachometer as angle_from_tachometer,
    check_finite as check_finite,
    difference_signal as difference_signal,
    regular_signal as regular_signal,
    residual_signal as residual_signal,
    resample_by_angle as resample_by_angle,
    time_synchronous_average as time_synchronous_average,
)
