"""
Monte Carlo over irregularity realisations: percentile bands
============================================================

One FRA class 6 profile is one draw of a random process: another seed gives another profile with
the same spectrum, and another peak force. You learn to run an ensemble of seeds with
:func:`metrovib.simulate_ensemble` (all realisations share the track, vehicle and factorisation)
and to summarise it with percentile bands: of the wheel-rail force along the track, of the peak
force, and of the one-third-octave levels of the rail acceleration.

Shortened: 8 seeds of the paper's 40 m/s case over its first 55 m (``run.x_end = 60``). The full
study is ``metrovib run examples/paper_40ms.toml -o out/mc.nc --seeds 1-64`` (one result file per
seed, ``out/mc_seed<N>.nc``), or a sweep over ``irregularity.seed`` summarised by
``metrovib sweep-plot`` (``docs/sweeps.md``).
"""

# %%
# Run the ensemble
# ----------------
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import metrovib
from metrovib.assess.metrics import record_band_levels

try:
    EXAMPLES = Path(__file__).resolve().parents[1]
except NameError:  # sphinx-gallery runs the script from its folder, without __file__
    EXAMPLES = Path.cwd().parent
case = metrovib.load_case(EXAMPLES / "paper_40ms.toml").updated(
    {"run.x_end": 60.0, "output.probes": [{"layer": "rail", "x": 40.0}]})
seeds = list(range(1, 9))
members = metrovib.simulate_ensemble(case, seeds)
forces = np.stack([m["contact_force"][:, 0] for m in members])      # N, (seed, time)
x = members[0]["wheel_position"][:, 0]
static_loads = np.array([m.counters["static_contact_force"] for m in members])
print(f"{len(members)} realisations, {members[0].counters['n_steps']} steps each, "
      f"{members[0].counters['wall_time_s']:.2f} s per realisation")
print(f"static wheel load of every member: {static_loads.min():.1f} .. {static_loads.max():.1f} N")

# %%
# Percentile bands of the force along the track
# ---------------------------------------------
# The static state is the same for every seed (the irregularity fades in over the first 5 m);
# after that the realisations spread. The band between the 5th and 95th percentiles over the
# seeds is what one expects at a point of the track; one seed is one possible line.
p5, p50, p95 = np.percentile(forces, [5, 50, 95], axis=0)
fig, ax = plt.subplots(figsize=(9, 3.6), layout="constrained")
ax.fill_between(x, p5 / 1e3, p95 / 1e3, color="#9dc3e6", label="5-95 %")
ax.plot(x, p50 / 1e3, color="#1f4e79", lw=0.9, label="median")
ax.plot(x, forces[0] / 1e3, color="#c55a11", lw=0.5, label=f"seed {seeds[0]}")
ax.set(xlabel="position of the wheel x [m]", ylabel="wheel-rail force [kN]",
       title=f"Wheel-rail force over {len(seeds)} irregularity realisations, 40 m/s")
ax.legend(ncol=3)

# %%
# The distribution of the peak force
# ----------------------------------
# Design checks use a high percentile of the peak over many realisations, not one run's peak.
peaks = forces.max(axis=1)
peak_percentiles = np.percentile(peaks, [5, 50, 95])
peak_p5, peak_p50, peak_p95 = (float(q) for q in peak_percentiles)
static_spread = float(np.ptp(static_loads))
print("peak force percentiles 5/50/95 [kN]:", np.round(peak_percentiles / 1e3, 2))
fig, ax = plt.subplots(figsize=(6, 3.4), layout="constrained")
ax.plot(np.sort(peaks) / 1e3, (np.arange(peaks.size) + 0.5) / peaks.size, "o-")
ax.set(xlabel="peak wheel-rail force [kN]", ylabel="fraction of realisations below",
       title="Empirical distribution of the peak force")

# %%
# Percentile bands of the one-third-octave levels
# -----------------------------------------------
# The same for the rail acceleration at x = 40 m: levels re 1e-6 m/s² per band, one set per seed
# (:func:`metrovib.assess.metrics.record_band_levels`, the levels the report and ``metrovib
# spectra`` use).
fs = 1.0 / case.run.dt
levels = np.stack([record_band_levels(m["acceleration"][:, 0], fs).level_db for m in members])
centres = record_band_levels(members[0]["acceleration"][:, 0], fs).centres_nominal
lo, med, hi = np.percentile(levels, [5, 50, 95], axis=0)
k = np.arange(centres.size)
fig, ax = plt.subplots(figsize=(9, 3.8), layout="constrained")
ax.fill_between(k, lo, hi, color="#c5e0b4", label="5-95 %")
ax.plot(k, med, "o-", color="#548235", ms=3, label="median")
ax.set_xticks(k, [f"{c:g}" for c in centres], rotation=90, fontsize=7)
ax.set(xlabel="one-third-octave band [Hz]", ylabel="rail acceleration level [dB re 1e-6 m/s²]",
       title="Rail acceleration at x = 40 m: spread over the realisations")
ax.legend()
spread_db = float(np.max(hi - lo))
print(f"largest 5-95 % spread of a band level: {spread_db:.1f} dB")
plt.show()
