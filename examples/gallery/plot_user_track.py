"""
Your own track form: register a model and run it
================================================

metrovib finds its track forms, vehicles, contact laws and irregularities in registries
(``docs/extending.md``). You learn to add a track form in a few lines - a schema (a frozen
pydantic model with units in every field) and a builder that returns the assembled track - to
register it, to run the paper's quarter car over it, and to check it against a closed form.

The track here is a rail on a Winkler foundation given by its *track modulus* k [N/m²], built by
composing the built-in ``beam`` builder. Under a static wheel load P its deflection is the
classical ``w(x) = P beta / (2 k) exp(-beta |x|) (cos beta|x| + sin beta|x|)`` with
``beta = (k / 4 EI)^(1/4)``, which the run must reproduce at t = 0.

Nothing is shortened: 30 m of travel at 20 m/s on a 50 m track. To use the model from case files
and the command line, put the schema, builder and ``register()`` call in a module of your own and
name it in the case (``[plugins] modules = ["my_module"]``) or in an entry point of your package.
"""

# %%
# The schema and the builder
# --------------------------
# The schema's ``model`` field names the model (its default is the name); every other field is a
# case key of ``[track]``. The builder takes the validated parameters and returns a
# :class:`metrovib.track.TrackSystem` (square symmetric M, C, K and a contact layer).
from pathlib import Path
from typing import Literal

import matplotlib.pyplot as plt
import numpy as np
from pydantic import Field

import metrovib
from metrovib.track.track_params import BeamSection, BeamTrackParams, SpringDashpot
from metrovib.case.params import NonNegative, Params, Positive
from metrovib.case.registry import TRACKS
from metrovib.track import build_beam


class ModulusTrack(Params):
    """A rail on a Winkler foundation given by its track modulus."""

    model: Literal["gallery_modulus"] = "gallery_modulus"
    length: Positive = Field(description="track length [m]")
    element_length: Positive = Field(description="element length [m]")
    rail: BeamSection = Field(description="rail beam (table)")
    modulus: Positive = Field(description="track modulus [N/m^2]")
    damping: NonNegative = Field(0.0, description="foundation damping [N s/m^2]")


def build_modulus_track(p: ModulusTrack):
    """A ``beam`` track whose foundation is the modulus (per metre of rail)."""
    return build_beam(BeamTrackParams(length=p.length, element_length=p.element_length, rail=p.rail,
                                      foundation=SpringDashpot(stiffness=p.modulus, damping=p.damping)))


# ``register`` checks the schema and the builder's signature; ``replace=True`` lets the script run
# twice in one Python session.
TRACKS.register("gallery_modulus", ModulusTrack, build_modulus_track, replace=True)

# %%
# A case that uses it
# -------------------
# The vehicle, contact and irregularity come from the paper's case; the ``[track]`` table names
# the new model. Probes on the rail around the wheel's starting point record the static
# deflection line.
try:
    EXAMPLES = Path(__file__).resolve().parents[1]
except NameError:  # sphinx-gallery runs the script from its folder, without __file__
    EXAMPLES = Path.cwd().parent
paper = metrovib.load_case(EXAMPLES / "paper_40ms.toml").to_dict()
modulus = 5.0e7                                   # N/m^2
x0 = 10.0                                         # m, where the wheel starts
offsets = np.arange(-4.0, 4.01, 0.5)              # m
data = {
    "name": "user-track",
    "track": {"model": "gallery_modulus", "length": 50.0, "element_length": 0.25,
              "rail": paper["track"]["rail"], "modulus": modulus, "damping": 5.0e4},
    "vehicle": paper["vehicle"],
    "contact": paper["contact"],
    "irregularity": dict(paper["irregularity"], wavelength_max=50.0),
    "run": {"speed": 20.0, "dt": 1.0e-4, "x_start": x0, "x_end": 40.0},
    "output": {"probes": [{"layer": "rail", "x": float(x0 + d)} for d in offsets]
               + [{"layer": "rail", "x": 25.0}]},
}
case = metrovib.case_from_dict(data, EXAMPLES)
result = metrovib.simulate(case)
print(f"track model {case.track.model!r}: {result.counters['n_steps']} steps, "
      f"peak contact force {result['contact_force'].max() / 1e3:.2f} kN")

# %%
# Check against the closed form
# -----------------------------
# At t = 0 the wheel rests at x0 under its static load P; the rail's deflection around it is the
# Winkler beam's.
P = result.counters["static_contact_force"]                       # N
EI = case.track.rail.E * case.track.rail.I                        # N m^2
beta = (modulus / (4 * EI)) ** 0.25                               # 1/m
xi = beta * np.abs(offsets)
w_exact = P * beta / (2 * modulus) * np.exp(-xi) * (np.cos(xi) + np.sin(xi))
w_model = result["displacement"][0, :offsets.size]
deflection_ratio = float(w_model[offsets == 0.0][0] / w_exact[offsets == 0.0][0])
print(f"static deflection under the wheel: {1e3 * w_model[offsets == 0.0][0]:.4f} mm "
      f"(closed form {1e3 * w_exact[offsets == 0.0][0]:.4f} mm, ratio {deflection_ratio:.4f})")

fig, (ax_w, ax_p) = plt.subplots(1, 2, figsize=(10, 3.6), layout="constrained")
xs = np.linspace(-4, 4, 200)
xx = beta * np.abs(xs)
ax_w.plot(xs, 1e3 * P * beta / (2 * modulus) * np.exp(-xx) * (np.cos(xx) + np.sin(xx)), "k-", lw=1,
          label="Winkler closed form")
ax_w.plot(offsets, 1e3 * w_model, "o", label="metrovib, user track")
ax_w.invert_yaxis()
ax_w.set(xlabel="distance from the wheel [m]", ylabel="rail deflection [mm] (+ down)",
         title="Static deflection line at t = 0")
ax_w.legend()

# %%
# The run itself: the wheel-rail force over the FRA irregularity and the rail at x = 25 m as the
# wheel passes it (t = 0.75 s).
ax_p.plot(result.time, result["contact_force"][:, 0] / 1e3, lw=0.7, label="wheel-rail force [kN]")
ax2 = ax_p.twinx()
ax2.plot(result.time, 1e3 * result["displacement"][:, -1], color="#c55a11", lw=0.8)
ax2.set_ylabel("rail deflection at x = 25 m [mm]", color="#c55a11")
ax_p.set(xlabel="time t [s]", ylabel="wheel-rail force [kN]", title="Quarter car on the user track")
plt.show()
