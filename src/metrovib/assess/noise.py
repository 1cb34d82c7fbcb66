"""Ground-borne noise: room sound pressure from floor velocity, A-weighting, FTA criteria.

A room surface of area S vibrating with mean-square velocity <v^2> radiates ``W = rho0 c0 sigma S <v^2>``
(sigma its radiation efficiency; Bies & Hansen, *Engineering Noise Control*, §6.7); in a diffuse field
``L_p = L_w + 10 lg(4 / A)`` (A the room's absorption area [m^2]). Hence, per band,

    L_p = L_v + 10 lg sigma + 10 lg(4 S / A) + 20 lg(rho0 c0 v_ref / p_ref)

with rho0 c0 = 1.21 kg/m^3 x 343 m/s = 415 Pa s/m and p_ref = 20 micro-Pa: the last term is -5.6 dB
for v_ref = 1 micro-inch/s (VdB) and -33.7 dB for v_ref = 1e-9 m/s. sigma = 1 and 4 S / A = 1
reproduce the FTA rule that the unweighted sound pressure level is about 5 dB below the room-surface
velocity level (FTA Report No. 0123, 2018, §6.4).

A-weighting: the analytic A-weighting of IEC 61672-1:2013 (Annex E: poles at 20.6, 107.7, 737.9 and
12194 Hz, ``A(f) = 20 lg R_A(f) + 2.00 dB``, 0 dB at 1 kHz); :data:`A_WEIGHTS` is the standard's nominal
table (the formula at the exact base-10 centres, rounded to 0.1 dB). Ground-borne noise is assessed in the
16-250 Hz bands (ISO 14837-1:2005; ``[assessment] noise_bands``).

The FTA's simpler route (Table 6-14) adds a constant K to the room-surface velocity level, chosen by
the frequency where the vibration spectrum peaks (:func:`fta_conversion_k`), and compares the result
with the criteria :data:`FTA_NOISE_CRITERIA_DBA`.
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

from ..case.params import AssessmentParams
from ..errors import CaseError
from .bands import check_choice, check_positive, check_signal, db20, even_extension, running_rms
from .weighting import V_REF_FTA

__all__ = ["RHO0_C0", "P_REF", "V_REF_VDB", "NOISE_EDGES", "A_WEIGHTS", "FTA_K_DB", "FTA_NOISE_CRITERIA_DBA",
           "EVENT_CLASSES", "velocity_to_pressure_db", "room_pressure_levels", "a_weight", "band_a_weights",
           "a_weighted_level", "fta_conversion_k", "fta_noise_dba", "max_running_a_weighted_level"]

RHO0_C0 = 415.0                  # characteristic impedance of air, 1.21 kg/m^3 x 343 m/s [Pa s/m]
P_REF = 20e-6                    # reference sound pressure [Pa]
V_REF_VDB = V_REF_FTA            # 1 micro-inch/s, the reference of VdB [m/s]

#: lower edge of the 16 Hz band and upper edge of the 250 Hz band (``[assessment] noise_bands``) [Hz]
NOISE_EDGES = AssessmentParams().edges("noise")

#: IEC 61672-1 nominal A-weights [dB] by nominal one-third-octave centre [Hz], 10 Hz - 20 kHz
A_WEIGHTS = MappingProxyType(dict(zip(
    (10, 12.5, 16, 20, 25, 31.5, 40, 50, 63, 80, 100, 125, 160, 200, 250, 315, 400, 500, 630, 800, 1000,
     1250, 1600, 2000, 2500, 3150, 4000, 5000, 6300, 8000, 10000, 12500, 16000, 20000),
    (-70.4, -63.4, -56.7, -50.5, -44.7, -39.4, -34.6, -30.2, -26.2, -22.5, -19.1, -16.1, -13.4, -10.9, -8.6,
     -6.6, -4.8, -3.2, -1.9, -0.8, 0.0, 0.6, 1.0, 1.2, 1.3, 1.2, 1.0, 0.5, -0.1, -1.1, -2.5, -4.3, -6.6, -9.3),
    strict=True)))

#: FTA Table 6-14: K [dB] of ``L_A = L_v + K`` by where the floor spectrum peaks (:func:`fta_conversion_k`)
FTA_K_DB = MappingProxyType({"low": -50.0, "typical": -35.0, "high": -20.0})

#: event classes of the FTA criteria: more than 70, 30 to 70, fewer than 30 events per day
EVENT_CLASSES = ("frequent", "occasional", "infrequent")


def _events(frequent, occasional, infrequent):
    return MappingProxyType(dict(zip(EVENT_CLASSES, (frequent, occasional, infrequent), strict=True)))


FTA_NOISE_CRITERIA_DBA = MappingProxyType({
    1: _events(None, None, None),            # vibration-sensitive: not applicable to noise
    2: _events(35.0, 38.0, 43.0),            # residences, buildings where people sleep
    3: _events(40.0, 43.0, 48.0),            # institutional, daytime use
    "concert_hall": _events(25.0, 25.0, 25.0),
    "tv_studio": _events(25.0, 25.0, 25.0),
    "recording_studio": _events(25.0, 25.0, 25.0),
    "auditorium": _events(30.0, 38.0, 38.0),
    "theatre": _events(35.0, 43.0, 43.0),
})
"""FTA ground-borne noise criteria [dBA re 20 micro-Pa] by land-use category (1-3) or special building
and event class (:data:`EVENT_CLASSES`). Source: FTA Transit Noise and Vibration Impact Assessment Manual,
FTA Report No. 0123 (2018), Table 6-3 (categories) and Table 6-4 (special buildings; one value for
occasional and infrequent events), as reproduced by a secondary source that cites the tables by number
(the acoustic-spaces package; assessment notes §2), not re-read from the manual. Category 1
(vibration-sensitive equipment) has no noise criterion (None)."""

_A1000 = -2.0                    # IEC 61672-1 normalisation constant A_1000 [dB]
#: IEC 61672-1 pole frequencies f1..f4 [Hz] as the standard rounds them: with these, the formula at the
#: exact centres rounds to every printed value of :data:`A_WEIGHTS`; the unrounded ones (20.598997,
#: 107.65265, 737.86223, 12194.217 Hz) differ by less than 0.01 dB but put 160 Hz at -13.35 dB
_POLES = (20.6, 107.7, 737.9, 12194.0)


def _r_a(f):
    """Linear A-weighting gain R_A(f) (IEC 61672-1), 0 at f = 0."""
    s = np.asarray(f, dtype=float) ** 2
    p1, p2, p3, p4 = (p * p for p in _POLES)
    return p4 * s ** 2 / ((s + p1) * np.sqrt((s + p2) * (s + p3)) * (s + p4))


def velocity_to_pressure_db(v_ref=V_REF_VDB):
    """``20 lg(rho0 c0 v_ref / p_ref)`` [dB]: from a velocity level re ``v_ref`` to a pressure level.

    Parameters
    ----------
    v_ref : float
        Reference velocity of the velocity level [m/s] (default 1 micro-inch/s: -5.6 dB; 1e-9 m/s:
        -33.7 dB).

    Returns
    -------
    float
        [dB].
    """
    v_ref = check_positive(v_ref, "v_ref", "m/s")
    return float(20 * np.log10(RHO0_C0 * v_ref / P_REF))


def room_pressure_levels(floor_vdb_bands, radiation_efficiency=1.0, radiating_area=None, absorption_area=None):
    """Unweighted sound pressure levels [dB re 20 micro-Pa] per band from the floor's velocity levels.

    ``L_p = L_v + 10 lg sigma + 10 lg(4 S / A) - 5.6 dB`` (module docstring). Without S and A the room
    term is 0 (the FTA's "about 5 dB below" the room-surface velocity level).

    Parameters
    ----------
    floor_vdb_bands : array_like, shape (..., n_bands)
        Floor velocity band levels L_v [VdB re 1 micro-inch/s].
    radiation_efficiency : float or array_like, shape (n_bands,)
        Radiation efficiency sigma [-], > 0.
    radiating_area : float, optional
        Radiating surface area S [m^2], > 0; give with ``absorption_area``.
    absorption_area : float, optional
        Room absorption area A [m^2 sabine], > 0; give with ``radiating_area``.

    Returns
    -------
    ndarray, shape of ``floor_vdb_bands``
        [dB re 20 micro-Pa].
    """
    lv = np.asarray(floor_vdb_bands, dtype=float)
    sigma = np.asarray(radiation_efficiency, dtype=float)
    if not np.all(np.isfinite(sigma) & (sigma > 0)):
        raise CaseError(f"radiation_efficiency: must be finite and > 0 (got {radiation_efficiency!r})",
                        key="radiation_efficiency")
    return lv + 10 * np.log10(sigma) + _room_db(radiating_area, absorption_area) + velocity_to_pressure_db()


def _room_db(radiating_area, absorption_area):
    """``10 lg(4 S / A)`` [dB], 0 without both."""
    if (radiating_area is None) != (absorption_area is None):
        raise CaseError("radiating_area, absorption_area: give both (the room term 10 lg(4 S / A)) or neither "
                        f"(got S = {radiating_area!r}, A = {absorption_area!r})", key="radiating_area")
    if radiating_area is None:
        return 0.0
    for key, val in (("radiating_area", radiating_area), ("absorption_area", absorption_area)):
        if not (np.isscalar(val) and np.isfinite(val) and val > 0):
            raise CaseError(f"{key}: must be a finite number > 0 m^2 (got {val!r})", key=key)
    return float(10 * np.log10(4 * radiating_area / absorption_area))


def a_weight(freqs):
    """A-weighting ``A(f) = 20 lg R_A(f) + 2.00 dB`` (IEC 61672-1) at frequencies.

    Parameters
    ----------
    freqs : float or array_like
        Frequencies [Hz], > 0.

    Returns
    -------
    float or ndarray
        [dB], shape of ``freqs``.
    """
    f = np.asarray(freqs, dtype=float)
    if not np.all(np.isfinite(f) & (f > 0)):
        raise CaseError(f"freqs: frequencies must be finite and > 0 Hz (got {freqs!r})", key="freqs")
    a = 20 * np.log10(_r_a(f)) - _A1000
    return float(a) if a.ndim == 0 else a


def _band_numbers(centres, key="centres"):
    """Base-10 band numbers n (centre 10^(n/10) Hz) of one-third-octave centres (nominal or exact, 2 %)."""
    f = np.atleast_1d(np.asarray(centres, dtype=float))
    if not np.all(np.isfinite(f) & (f > 0)):
        raise CaseError(f"{key}: band centres must be finite and > 0 Hz (got {centres!r})", key=key)
    n = np.round(10 * np.log10(f)).astype(int)
    bad = np.abs(f / 10.0 ** (n / 10) - 1) > 0.02
    if np.any(bad):
        raise CaseError(f"{key}: {f[bad]} Hz are not one-third-octave centres (nominal or exact base-10, "
                        "IEC 61260-1: ..., 16, 20, 25, 31.5, 40, ... Hz)", key=key)
    return n


def band_a_weights(centres):
    """A-weights [dB] of one-third-octave bands: :func:`a_weight` at each band's exact base-10 centre.

    Nominal (31.5) and exact (31.62) centres select the same band and weight.

    Parameters
    ----------
    centres : array_like, shape (n_bands,)
        Band centres [Hz], nominal or exact (within 2 %).

    Returns
    -------
    ndarray, shape (n_bands,)
        [dB].
    """
    return np.atleast_1d(a_weight(10.0 ** (_band_numbers(centres) / 10)))


def a_weighted_level(band_levels, centres):
    """A-weighted overall level ``10 lg sum_i 10^((L_i + A_i) / 10)`` [dB(A)] of band levels.

    Parameters
    ----------
    band_levels : array_like, shape (..., n_bands)
        Unweighted band sound pressure levels L_i [dB re 20 micro-Pa] (-inf for an empty band).
    centres : array_like, shape (n_bands,)
        Band centres [Hz] (:func:`band_a_weights`).

    Returns
    -------
    float or ndarray, shape (...)
        [dB(A) re 20 micro-Pa].
    """
    lp = np.asarray(band_levels, dtype=float)
    w = band_a_weights(centres)
    if lp.shape[-1:] != w.shape:
        raise CaseError(f"band_levels: last axis has {lp.shape[-1:]} bands, centres {w.size}", key="band_levels")
    with np.errstate(divide="ignore"):
        out = 10 * np.log10(np.sum(10 ** ((lp + w) / 10), axis=-1))
    return float(out) if out.ndim == 0 else out


def fta_conversion_k(floor_vdb_bands, centres):
    """FTA Table 6-14 conversion K [dB] from the band where the floor velocity spectrum peaks.

    The peak band is the one of highest unweighted velocity level (the lowest of equal ones). Its
    nominal centre selects K: 25 Hz and below (peak < 30 Hz) -50 dB; 31.5, 40, 50 Hz (30-60 Hz,
    "most subways") -35 dB; 63 Hz and above (> 60 Hz) -20 dB (:data:`FTA_K_DB`).

    Parameters
    ----------
    floor_vdb_bands : array_like, shape (n_bands,)
        Floor velocity band levels [VdB re 1 micro-inch/s].
    centres : array_like, shape (n_bands,)
        Band centres [Hz], nominal or exact.

    Returns
    -------
    float
        K [dB].
    """
    lv = np.asarray(floor_vdb_bands, dtype=float)
    n = _band_numbers(centres)
    if lv.shape != n.shape or not np.any(np.isfinite(lv)) or np.any(np.isnan(lv) | (lv == np.inf)):
        raise CaseError(f"floor_vdb_bands: need one level per band centre ({n.size}), not NaN or +inf, at least "
                        f"one finite (got {floor_vdb_bands!r})", key="floor_vdb_bands")
    peak = int(n[np.argmax(lv)])
    cls = "low" if peak <= 14 else "typical" if peak <= 17 else "high"   # 14: 25 Hz, 17: 50 Hz
    return FTA_K_DB[cls]


def fta_noise_dba(floor_vdb_overall, floor_vdb_bands, centres):
    """FTA ground-borne noise level ``L_A = L_v + K`` [dBA] (Table 6-14, :func:`fta_conversion_k`).

    Parameters
    ----------
    floor_vdb_overall : float
        Overall floor velocity level [VdB re 1 micro-inch/s].
    floor_vdb_bands : array_like, shape (n_bands,)
        Floor velocity band levels [VdB], for the peak band.
    centres : array_like, shape (n_bands,)
        Band centres [Hz].

    Returns
    -------
    float
        [dBA re 20 micro-Pa].
    """
    return float(floor_vdb_overall) + fta_conversion_k(floor_vdb_bands, centres)


def max_running_a_weighted_level(v, dt, *, radiation_efficiency=1.0, radiating_area=None, absorption_area=None,
                                 edges=NOISE_EDGES, window=1.0, kind="linear"):
    """Maximum running A-weighted sound pressure level [dB(A) re 20 micro-Pa] radiated by a floor record.

    The record is continued evenly (:func:`metrovib.assess.even_extension`, as
    :func:`metrovib.assess.record_fta_level` does) and filtered in the frequency domain with zero phase:
    each FFT line within ``edges`` is multiplied by ``rho0 c0 sqrt(sigma 4 S / A) R_A(f)``, the others
    set to zero; the maximum ``window`` running rms (:func:`metrovib.assess.running_rms`) of the first
    n samples, ``20 lg(p_A / 20 micro-Pa)``. For a steady tone of rms velocity v inside the band this is
    ``20 lg(v / 1 micro-inch/s) - 5.6 dB + A(f)`` plus the room terms (:func:`room_pressure_levels`).

    A passage starts and ends quiet in this band. A record cut through a steady vibration has an end
    effect: the even extension is continuous but has a kink at the joins, whose broadband content the
    A-weighting lifts, so the first and last windows read high (a 40 Hz tone cut at full amplitude:
    +0.1 dB; a 5 Hz tone cut so leaks about 35 dB below the level of a 40 Hz tone of the same velocity).

    Parameters
    ----------
    v : array_like, shape (n,)
        Floor velocity [m/s], finite.
    dt : float
        Time step [s].
    radiation_efficiency : float
        Radiation efficiency sigma [-], > 0 (one value for all frequencies).
    radiating_area, absorption_area : float, optional
        Radiating area S and room absorption area A [m^2] (both or neither).
    edges : (float, float)
        Lowest and highest frequency kept [Hz] (default 14.13-281.8 Hz: the 16-250 Hz bands).
    window : float
        Running-rms averaging time [s].
    kind : {"linear", "exponential"}
        Averaging of :func:`metrovib.assess.running_rms` (exponential with 1 s: the "slow" meter).

    Returns
    -------
    float
        [dB(A) re 20 micro-Pa].
    """
    x = check_signal(v, "v")
    dt = check_positive(dt, "dt", "s")
    sigma = check_positive(radiation_efficiency, "radiation_efficiency", "-")
    check_choice(kind, "kind", ("linear", "exponential"))
    lo, hi = (float(e) for e in edges)
    if not 0 <= lo < hi:
        raise CaseError(f"edges: need 0 <= lower < upper [Hz] (got {edges!r})", key="edges")
    gain = RHO0_C0 * np.sqrt(sigma * 10 ** (_room_db(radiating_area, absorption_area) / 10)) * 10 ** (-_A1000 / 20)
    y = even_extension(x)
    f = np.fft.rfftfreq(y.size, dt)
    h = np.where((f >= lo) & (f <= hi), gain * _r_a(f), 0.0)
    p = np.fft.irfft(np.fft.rfft(y) * h, y.size)[: x.size]
    _, r = running_rms(p, 1.0 / dt, window, kind)
    return float(db20(r.max() / P_REF))
