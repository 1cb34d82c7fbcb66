"""
A full train passage and its HTML report
========================================

A Delhi-Metro-type 6-car train (24 wheels on one rail, preset ``delhi_metro_6car``) at 45 km/h
over the paper's slab track. You learn to run a train, check that its wheels carry the train's
weight, save the result, write the self-contained HTML report
(:func:`metrovib.report.html.write_report`, the ``metrovib report`` command) and look at one of
its figures.

Shortened: the leading wheel travels 20 m instead of 170 m (``run.x_end = 160`` instead of 310:
1.6 s, 16,000 steps) and the probes move from x = 160.5 m to 150.5 m, so that the first two
bogies pass them. The full passage is
``metrovib run examples/delhi_metro_train.toml -o out/train.nc`` then
``metrovib report out/train.nc -o out/train.html`` (136,000 steps, under a minute).
"""

# %%
# Run the train
# -------------
import base64
import io
import re
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import metrovib
from metrovib.report.html import write_report

try:
    EXAMPLES = Path(__file__).resolve().parents[1]
except NameError:  # sphinx-gallery runs the script from its folder, without __file__
    EXAMPLES = Path.cwd().parent
train = metrovib.load_case(EXAMPLES / "delhi_metro_train.toml")
short = train.updated({"run.x_end": train.run.x_start + 20.0,
                       "output.probes": [{"layer": layer, "x": 150.5} for layer in ("rail", "slab", "base")]})
result = metrovib.simulate(short)
forces = result["contact_force"]                      # N, (time, wheel)
print(f"{result.n_wheels} wheels, {result.counters['n_steps']} steps, "
      f"wall {result.counters['wall_time_s']:.1f} s")

# %%
# The wheels carry the train
# --------------------------
# At t = 0 the system is in static equilibrium: the wheel loads add up to the weight of the train
# on one rail, and over the run each wheel's force swings about its static load.
static_loads = forces[0]
train_weight = short.run.gravity * metrovib.build_model(short).vehicle.total_mass
print(f"sum of static wheel loads {static_loads.sum() / 1e3:.1f} kN = g x mass on one rail "
      f"{train_weight / 1e3:.1f} kN")
mean_over_static = forces.mean(axis=0) / static_loads
print(f"mean force / static load per wheel: {mean_over_static.min():.4f} .. {mean_over_static.max():.4f}")
weight_error = float(abs(static_loads.sum() / train_weight - 1.0))
mean_load_error = float(np.abs(mean_over_static - 1.0).max())

# %%
# The HTML report
# ---------------
# The report is one HTML file with every figure inlined: spectra, one-third-octave levels against
# the GB 10070 and FTA criteria, the receptance and the P2 resonance, forces into the structure.
# Here it goes to a temporary folder; open ``report.html`` in a browser.
build = Path(tempfile.mkdtemp(prefix="metrovib-gallery-"))
result.save(build / "train.nc")
report = write_report(build / "train.nc", build / "report.html", base_dir=EXAMPLES)
report_size_kb = report.stat().st_size / 1e3
print(f"wrote {report} ({report_size_kb:.0f} kB)")

# %%
# One of the report's figures
# ---------------------------
# The figures are inlined as PNG, each in a ``<figure>`` with its caption. Here is the one of the
# one-third-octave levels on the rail, slab and base (the source, inside the tunnel) with the
# GB 10070 limits, read back from the HTML file. The criteria are drawn for orientation only: they
# apply in buildings, after propagation through the ground (see the tutorial). To draw the same
# figure yourself: ``fig_bands(plt, assess(result.to_xarray()))`` with
# :func:`metrovib.assess.assessment.assess` and :func:`metrovib.report.figures.fig_bands`.
html = report.read_text(encoding="utf-8")
figures = re.findall(r'<img alt="Figure (\d+)" src="data:image/png;base64,([^"]+)">'
                     r"<figcaption>(.*?)</figcaption>", html)
n_report_figures = len(figures)
number, data, caption = next(f for f in figures if "One-third-octave acceleration levels" in f[2])
image = plt.imread(io.BytesIO(base64.b64decode(data)), format="png")
fig, ax = plt.subplots(figsize=(10, 4.4), layout="constrained")
ax.imshow(image)
ax.set_axis_off()
print(f"{n_report_figures} figures in the report; shown: figure {number}")

# %%
# And the wheel-rail forces straight from the result: every wheel of the first cars rises and
# falls with the irregularity about its static load.
fig, ax = plt.subplots(figsize=(9, 3.4), layout="constrained")
for w in range(0, result.n_wheels, 4):
    ax.plot(result.time, forces[:, w] / 1e3, lw=0.6, label=f"wheel {w}")
ax.set(xlabel="time t [s]", ylabel="wheel-rail force [kN]", title="Wheel-rail force, every 4th wheel")
ax.legend(ncol=3, fontsize=7)
plt.show()
