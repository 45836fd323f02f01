"""Vibration signal processing as pure JAX functions: spectra, time-synchronous averaging,
the regular / residual / difference signals, the Hilbert envelope and the condition indicators. The same functions
process simulated and measured records; all work under jit and vmap."""

from .. import _config as _config  # float64 on before any JAX computation
from ._acquisition import PASSBAND as PASSBAND
from ._acquisition import STOPBAND as STOPBAND
from ._acquisition import Acquired as Acquired
from ._acquisition import AcquisitionPlan as AcquisitionPlan
from ._acquisition import acquire as acquire
from ._acquisition import acquisition_filter as acquisition_filter
from ._acquisition import channel_sources as channel_sources
from ._acquisition import decimate as decimate
from ._acquisition import decimation_filter as decimation_filter
from ._acquisition import oversampling_factor as oversampling_factor
from ._indicators import crest_factor as crest_factor
from ._indicators import energy_ratio as energy_ratio
from ._indicators import fm0 as fm0
from ._indicators import fm4 as fm4
from ._indicators import indicators as indicators
from ._indicators import kurtosis as kurtosis
from ._indicators import m6a as m6a
from ._indicators import m8a as m8a
from ._indicators import na4 as na4
from ._indicators import nb4 as nb4
from ._indicators import peak as peak
from ._indicators import rms as rms
from ._indicators import sideband_level as sideband_level
from ._indicators import sideband_level_factor as sideband_level_factor
from ._indicators import sideband_table as sideband_table
from ._spectrum import amplitude_spectrum as amplitude_spectrum
from ._spectrum import band_pass as band_pass
from ._spectrum import envelope as envelope
from ._spectrum import envelope_spectrum as envelope_spectrum
from ._spectrum import welch_psd as welch_psd
from ._tachometer import check_pulses as check_pulses
from ._tachometer import check_speed as check_speed
from ._tachometer import detect_pulses as detect_pulses
from ._tachometer import measured_speed_hz as measured_speed_hz
from ._tachometer import tachometer_angle as tachometer_angle
from ._tachometer import tachometer_pulses as tachometer_pulses
from ._tsa import angle_from_tachometer as angle_from_tachometer
from ._tsa import check_finite as check_finite
from ._tsa import difference_signal as difference_signal
from ._tsa import regular_signal as regular_signal
from ._tsa import resample_by_angle as resample_by_angle
from ._tsa import residual_signal as residual_signal
from ._tsa import time_synchronous_average as time_synchronous_average
