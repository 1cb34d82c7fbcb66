"""
The paper's two cases: 10 and 40 m/s
====================================

The paper's quarter car (a CRH3-type car reduced to one wheel) runs over its three-layer slab
track (rail, precast slab, support layer on CA mortar and the hydraulically bonded layer) with an
FRA class 6 irregularity, at 10 and at 40 m/s. You learn how to load a case file, run it, look at
the paper's figures with :func:`metrovib.report.plots.paper_figures` (the figures
``Result.plot()`` returns) and compare the wheel-rail force, the rail, slab and support responses
and their spectra at the two speeds.

Both cases run in full here (``examples/paper_10ms.toml`` and ``examples/paper_40ms.toml``, 110 m
of travel at dt = 0.1 ms: 110,000 and 27,500 steps), a few seconds in all. On the command line the
same runs are ``metrovib run examples/paper_40ms.toml -o out/paper_40ms.nc`` followed by
``metrovib plot out/paper_40ms.nc -o out/figures``.
"""

# %%
# Load and run the two cases
# --------------------------
# A case file is TOML in SI units; :func:`metrovib.load_case` validates it and returns a frozen
# case. :func:`metrovib.simulate` starts from static equilibrium and steps the coupled
# vehicle-track system in time (Newmark average acceleration, exact Hertz contact per step).
from pathlib import Path

import matplotlib.pyplot as plt

import metrovib
from metrovib.assess.spectra import psd_welch
from metrovib.report.plots import paper_figures

try:
    EXAMPLES = Path(__file__).resolve().parents[1]
except NameError:  # sphinx-gallery runs the script from its folder, without __file__
    EXAMPLES = Path.cwd().parent
results = {}
for name in ("paper_10ms", "paper_40ms"):
    case = metrovib.load_case(EXAMPLES / f"{name}.toml")
    results[case.run.speed] = metrovib.simulate(case)
    r = results[case.run.speed]
    print(f"{name}: {r.counters['n_steps']} steps, static wheel load {r.counters['static_contact_force'] / 1e3:.2f} kN, "
          f"peak contact force {r['contact_force'].max() / 1e3:.2f} kN, wall {r.counters['wall_time_s']:.2f} s")

static_load = results[40.0].counters["static_contact_force"]       # N, the paper's 76.0 kN
peak_force = {v: float(r["contact_force"].max()) for v, r in results.items()}

# %%
# The paper's figures at 40 m/s
# -----------------------------
# ``paper_figures`` takes the result as an :class:`xarray.Dataset` (``result.to_xarray()``, or a
# saved file opened with :func:`metrovib.open_result`) and a figure factory; with
# ``matplotlib.pyplot`` as the factory the figures appear as ordinary pyplot figures.
# ``result.plot()`` returns the same figures without touching pyplot, ready to ``savefig``.
figs = paper_figures(results[40.0].to_xarray(), plt)
print("figures:", ", ".join(figs))

# %%
# Wheel-rail force at both speeds
# -------------------------------
# The force oscillates about the static wheel load; its swing grows with speed because the
# irregularity's wavelengths (1.5-120 m) are passed faster and reach the wheel-track resonance.
fig, ax = plt.subplots(figsize=(8, 3.4), layout="constrained")
for v, r in results.items():
    x = r["wheel_position"][:, 0]
    ax.plot(x, r["contact_force"][:, 0] / 1e3, lw=0.7, label=f"{v:g} m/s")
ax.axhline(static_load / 1e3, color="k", ls="--", lw=0.8, label="static load")
ax.set(xlabel="position of the wheel x [m]", ylabel="wheel-rail force P [kN]",
       title="Wheel-rail force over the same irregularity")
ax.legend()

# %%
# Rail, slab and support responses
# --------------------------------
# The probes sit at mid-track (x = 60 m) on the three layers; each layer moves less than the one
# above it. Displacements are positive downward.
fig, axes = plt.subplots(3, 2, figsize=(9, 6), sharex="col", layout="constrained")
for j, (v, r) in enumerate(results.items()):
    for i, layer in enumerate(r.probe_layer):
        axes[i, j].plot(r.time, 1e3 * r["displacement"][:, i], lw=0.7)
        axes[i, j].set_ylabel(f"{layer} w [mm]")
    axes[0, j].set_title(f"{v:g} m/s")
    axes[-1, j].set_xlabel("time t [s]")

# %%
# Acceleration spectra
# --------------------
# Welch spectra of the probe accelerations (``metrovib.assess.spectra.psd_welch``). At 40 m/s the
# fastener passing frequency v / 0.6 m = 66.7 Hz and its harmonics stand out; at 10 m/s they sit
# at 16.7 Hz and multiples.
fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True, layout="constrained")
for ax, (v, r) in zip(axes, results.items()):
    fs = 1.0 / (r.time[1] - r.time[0])
    for i, layer in enumerate(r.probe_layer):
        f, pxx = psd_welch(r["acceleration"][:, i], fs, nperseg=4096)
        ok = (f > 2) & (f < 1000)
        ax.loglog(f[ok], pxx[ok], lw=0.8, label=layer)
    for k in range(1, 4):
        ax.axvline(k * v / 0.6, color="0.5", ls=":", lw=0.8)
    ax.set(title=f"{v:g} m/s (dotted: fastener passing)", xlabel="f [Hz]")
axes[0].set_ylabel("acceleration PSD [(m/s²)²/Hz]")
axes[0].legend()
plt.show()
