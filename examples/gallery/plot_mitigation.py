"""
Mitigation: which track form puts less force into the tunnel invert?
====================================================================

Vibration at buildings starts as force into the tunnel invert. You learn to compare track forms
under the same vehicle and irregularity and to read their *insertion loss*: the one-third-octave
level of the dynamic force into the invert (``ground_force``) of a reference track minus that of
the alternative, ``IL = L_ref - L`` [dB], positive where the alternative puts less force in. Four
forms (``docs/track-forms.md``):

1. the paper's slab track with stiff pads (60 MN/m), the reference;
2. the same slab track with resilient pads (17 MN/m);
3. a steel-spring floating slab (track preset ``fst_steel_spring``, f0 = 7.3 Hz);
4. a floating slab on an elastomer mat (track preset ``fst_elastomer_mat``, f0 = 15.1 Hz).

Every track has the rail meshed at two elements per 0.6 m fastener bay.

Shortened: the paper's quarter car at 45 km/h on a 60 m track over 40 m of travel at
dt = 0.2 ms, instead of the 6-car Delhi train over 170 m; bands from 8 Hz. The full comparison is
``python examples/mitigation_fst.py`` (several minutes); for two result files,
``metrovib report A.nc --reference B.nc`` adds the insertion loss to the report.
"""

# %%
# Four cases from one
# -------------------
# A case is data: :meth:`Case.to_dict` gives its tables, :func:`metrovib.case_from_dict` validates
# an edited copy. The floating slabs replace the ``[track]`` table by a preset (plus the length);
# the slab track with resilient pads is one dotted override, ``track.pad.stiffness``.
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import metrovib
from metrovib.report.insertion_loss import insertion_loss

try:
    EXAMPLES = Path(__file__).resolve().parents[1]
except NameError:  # sphinx-gallery runs the script from its folder, without __file__
    EXAMPLES = Path.cwd().parent
data = metrovib.load_case(EXAMPLES / "paper_40ms.toml").to_dict()
data["run"].update(speed=12.5, x_start=10.0, x_end=50.0, dt=2e-4)
data["output"] = {"probes": [], "every": 1}
data["track"].update(length=60.0, element_length=0.3, pad=dict(data["track"]["pad"], spacing=0.6))
slab = metrovib.case_from_dict(data, EXAMPLES)


def floating_slab(preset):
    """The same case on a floating slab track preset."""
    d = dict(data, track={"preset": preset, "length": 60.0, "rayleigh": data["track"]["rayleigh"]})
    return metrovib.case_from_dict(d, EXAMPLES)


cases = {
    "slab3, stiff pads": slab,
    "slab3, resilient pads": slab.updated({"track.pad.stiffness": 1.7e7}),
    "FST steel springs": floating_slab("fst_steel_spring"),
    "FST elastomer mat": floating_slab("fst_elastomer_mat"),
}
results = {name: metrovib.simulate(c) for name, c in cases.items()}

# %%
# The force into the invert
# -------------------------
# ``ground_force`` is the total force through the lowest spring layer into the rigid invert (the
# HBL under the slab track, the bearings or the mat under the floating slabs), + downward. Its
# mean is the vehicle's weight; what matters for vibration is how it fluctuates.
fig, ax = plt.subplots(figsize=(9, 3.6), layout="constrained")
for name, r in results.items():
    ax.plot(r.time, r["ground_force"] / 1e3, lw=0.7, label=name)
ax.set(xlabel="time t [s]", ylabel="force into the invert [kN]", title="Total force into the invert")
ax.legend(fontsize=7, ncol=2)

# %%
# Insertion loss
# --------------
# :func:`metrovib.report.insertion_loss.insertion_loss` takes the two force histories and returns
# the band centres, the insertion loss and both levels (dB re 1 N, dynamic part).
ref_name = "slab3, stiff pads"
ref = results[ref_name]
il = {}
for name, r in results.items():
    if name != ref_name:
        centres, il[name], _, _ = insertion_loss(r.time, r["ground_force"], ref.time, ref["ground_force"],
                                                 fmin=8.0, fmax=200.0)
print("band [Hz] " + "".join(f"{n:>24s}" for n in il))
for i, f in enumerate(centres):
    print(f"{f:9g} " + "".join(f"{il[n][i]:24.1f}" for n in il))

fig, ax = plt.subplots(figsize=(9, 4), layout="constrained")
k = np.arange(len(centres))
for name, v in il.items():
    ax.plot(k, v, "o-", ms=3.5, label=name)
ax.axhline(0.0, color="0.4", lw=0.8)
ax.set_xticks(k, [f"{c:g}" for c in centres], rotation=90)
ax.set(xlabel="one-third-octave band [Hz]", ylabel=f"insertion loss re {ref_name} [dB]",
       title="Force into the invert: insertion loss (positive: less force)")
ax.legend()
band = list(np.round(centres, 1))
il_63 = {name: float(v[band.index(63.0)]) for name, v in il.items()}

# %%
# Reading it
# ----------
# A floating slab is a mass on a spring: below its natural frequency f0 it passes the force on,
# near f0 it amplifies it, and well above it isolates. Here both floating slabs put 7-30 dB less
# force into the invert in the 40-160 Hz bands; the elastomer mat amplifies strongly in the 16 Hz
# band, near its own f0, and both amplify in some bands below 40 Hz (this 3 s record makes the
# lowest bands rough: the full run is smoother). The resilient pads gain most, 13 dB, in the
# 63 Hz band, where the stiff-pad track has its P2 resonance (55.6 Hz; see the Delhi example).
# Which form meets the criteria at a building also depends on the ground path: see the tutorial.
plt.show()
