"""
Time-step and mesh convergence on the paper's case
==================================================

How fine must dt and the rail mesh be? You learn to check it yourself: run the paper's 40 m/s
case with the time step halved three times and read the *observed order* of convergence of the
peak rail deflection and of the wheel-rail force, then refine the rail mesh below the fastener bay
(``[track.pad] spacing`` keeps the fasteners 0.6 m apart while the rail elements shrink) and see
how much the peak force and the rail acceleration change.

Shortened: the runs stop after 30 m of travel (``run.x_end = 35``: 0.75 s, the first peaks of the
FRA class 6 irregularity) and the mesh study after 20 m; the probe is moved to x = 20 m, inside the
window. For the full study remove the two ``run.x_end`` overrides and put the probe back at 60 m
(a few minutes).
"""

# %%
# Halving the time step
# ---------------------
# Newmark's average-acceleration rule is second order: each halving of dt should divide the change
# of a smooth quantity by 4. With ``output.every = 2**k`` every run keeps the same output times, so
# histories can be compared point by point. The order from three successive results
# ``q(dt), q(dt/2), q(dt/4)`` is ``p = log2(|q(dt) - q(dt/2)| / |q(dt/2) - q(dt/4)|)``.
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import metrovib

try:
    EXAMPLES = Path(__file__).resolve().parents[1]
except NameError:  # sphinx-gallery runs the script from its folder, without __file__
    EXAMPLES = Path.cwd().parent
paper = metrovib.load_case(EXAMPLES / "paper_40ms.toml")
short = paper.updated({"run.x_end": 35.0, "output.probes": [{"layer": "rail", "x": 20.0}]})

dts = [4e-4, 2e-4, 1e-4, 5e-5]
runs = [metrovib.simulate(short.updated({"run.dt": dt, "output.every": 2 ** k})) for k, dt in enumerate(dts)]
peak_w = np.array([r["displacement"][:, 0].max() for r in runs])          # m
peak_p = np.array([r["contact_force"][:, 0].max() for r in runs])         # N
history_change = np.array([np.sqrt(np.mean((a["contact_force"][:, 0] - b["contact_force"][:, 0]) ** 2))
                           for a, b in zip(runs[:-1], runs[1:])])         # N, RMS change per halving


def observed_orders(q):
    """log2 of the ratio of successive changes of a sequence computed with dt, dt/2, dt/4, ..."""
    d = np.abs(np.diff(q))
    return np.log2(d[:-1] / d[1:])


order_w = observed_orders(peak_w)
order_p = observed_orders(peak_p)
order_history = np.log2(history_change[:-1] / history_change[1:])
print("dt [s]      peak rail deflection [mm]   peak force [kN]")
for dt, w, p in zip(dts, peak_w, peak_p):
    print(f"{dt:8.1e}   {1e3 * w:.7f}                {p / 1e3:.4f}")
print("observed order, peak rail deflection:", np.round(order_w, 2))
print("observed order, peak contact force:  ", np.round(order_p, 2))
print("observed order, force history (RMS): ", np.round(order_history, 2))
observed_order = float(order_w[-1])

# %%
# The peak deflection converges at order 2.0. The peak *force* is noisier (1.5-2.5): the peak
# moves between output samples as dt changes. The RMS change of the whole force history is the
# steadier measure. At dt = 0.1 ms (the paper's value) the peak force is within 0.1 N of its
# converged value.
fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
h = np.array(dts[:-1])
ax.loglog(h, np.abs(np.diff(peak_w)) * 1e3, "o-", label="peak rail deflection [mm]")
ax.loglog(h, history_change / 1e3, "s-", label="force history, RMS [kN]")
ax.loglog(h, 1e3 * np.abs(np.diff(peak_w))[0] * (h / h[0]) ** 2, "k--", lw=0.8, label="slope 2")
ax.set(xlabel="time step dt [s]", ylabel="change when dt is halved",
       title="Time-step convergence (paper case, 40 m/s)")
ax.legend()

# %%
# Refining the rail mesh
# ----------------------
# The paper meshes the rail with one element per fastener bay (0.6 m). With
# ``track.pad.spacing = 0.6`` the rail, slab and support can be meshed finer while the discrete
# fasteners stay 0.6 m apart. The peak force changes by a fraction of a percent, the rail
# acceleration (which carries the pinned-pinned frequencies of the bay) more.
mesh_case = short.updated({"run.x_end": 25.0})
element_lengths = [0.6, 0.3, 0.15]
mesh_runs = [metrovib.simulate(mesh_case.updated({"track.element_length": h, "track.pad.spacing": 0.6}))
             for h in element_lengths]
for h, r in zip(element_lengths, mesh_runs):
    print(f"element length {h:5.3f} m: peak force {r['contact_force'].max() / 1e3:.3f} kN, "
          f"peak rail deflection {1e3 * r['displacement'][:, 0].max():.5f} mm, "
          f"peak |rail acceleration| {np.abs(r['acceleration'][:, 0]).max():.3f} m/s²")
mesh_change = abs(mesh_runs[-1]["contact_force"].max() / mesh_runs[0]["contact_force"].max() - 1)

fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True, layout="constrained")
for h, r in zip(element_lengths, mesh_runs):
    axes[0].plot(r.time, r["contact_force"][:, 0] / 1e3, lw=0.7, label=f"{h:g} m")
    axes[1].plot(r.time, r["acceleration"][:, 0], lw=0.5)
axes[0].set(ylabel="wheel-rail force [kN]", title="Rail elements per fastener bay: 1, 2, 4")
axes[1].set(ylabel="rail acceleration at x = 20 m [m/s²]", xlabel="time t [s]")
axes[0].legend(title="rail element length")
plt.show()
