"""Vibration assessment: bands, spectra, frequency weightings, levels and per-run metrics.

Modules, leaf first (no cycles):

- :mod:`~metrovib.assess.bands`: one-third-octave bands, running RMS, input checks;
- :mod:`~metrovib.assess.spectra`: sampling rate, PSD, amplitude spectra, dominant frequencies;
- :mod:`~metrovib.assess.weighting`: Z weights and VLz, W_k, FTA velocity level, criteria tables;
- :mod:`~metrovib.assess.assessment`: the numbers of a result's report (levels per probe,
  excitation mechanisms, band tables);
- :mod:`~metrovib.assess.record_levels`: whole-record levels of a passage: band levels without
  leakage, overall levels band-limited to the ``[assessment]`` bands;
- :mod:`~metrovib.assess.metrics`: the scalar metrics of one run (peaks, percentiles, levels);
- :mod:`~metrovib.assess.noise`: ground-borne noise from floor velocity (room sound pressure,
  A-weighting, the FTA conversion and criteria).
"""

from .bands import (A_REF, ThirdOctaveResult, band_limited, even_extension, running_rms,  # noqa: F401
                    third_octave_centres, third_octave_levels)
from .record_levels import record_awk, record_band_levels, record_fta_level, record_vlz  # noqa: F401
from .spectra import amplitude_spectrum, dominant_frequencies, psd_welch, sampling_rate  # noqa: F401
from .weighting import (FTA_CRITERIA_VDB, GB10070_LIMITS_DB, V_REF_FTA, Z_WEIGHTS_DB, awk_rms,  # noqa: F401
                        fta_velocity_level, velocity_level_db, vlz, vlz_max, weighted_acceleration_wk,
                        wk_response, wk_weighting_db, z_weighting_db)

__all__ = ["A_REF", "ThirdOctaveResult", "running_rms", "third_octave_centres", "third_octave_levels",
           "band_limited", "even_extension", "record_awk", "record_band_levels", "record_fta_level", "record_vlz",
           "amplitude_spectrum", "dominant_frequencies", "psd_welch", "sampling_rate",
           "FTA_CRITERIA_VDB", "GB10070_LIMITS_DB", "V_REF_FTA", "Z_WEIGHTS_DB", "awk_rms", "fta_velocity_level",
           "velocity_level_db", "vlz", "vlz_max", "weighted_acceleration_wk", "wk_response", "wk_weighting_db",
           "z_weighting_db"]
