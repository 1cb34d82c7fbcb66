"""
Why 35-40 Hz? The Delhi Metro question step by step
===================================================

Vibration measured near the Delhi Metro peaks at 35-40 Hz for trains at 40-50 km/h. Which
mechanism puts energy there? You learn to set every candidate against that band with metrovib's
frequency-domain tools, before any time stepping:

1. the wavelengths of the rail irregularity that a wheel at 40-50 km/h turns into 35-40 Hz;
2. the fastener (support) passing frequency v / a and its harmonics, which move with speed;
3. the track receptance (:func:`metrovib.assess.receptance.receptances`) and its resonances;
4. the coupled wheel-on-rail (P2) resonance (:func:`metrovib.assess.resonance.wheel_track_resonance`),
   fixed by the unsprung mass, the contact spring and the rail's receptance - and so by the pad
   stiffness;

and then to confirm the answer with one time-domain run.

Shortened: the time-domain run covers 25 m (2 s at 45 km/h) of ``examples/delhi_resilient.toml``
instead of 110 m, at one speed. The full study over three speeds, two pad stiffnesses and two
excitations is ``python examples/delhi_band.py`` (about a minute).
"""

# %%
# The two tracks
# --------------
# ``examples/delhi_resilient.toml`` is the paper's slab track with resilient 17 MN/m pads (the
# Delhi fastening's stiffness is not published) and FRA class 6 plus in-service roughness: the
# CNOSSOS-EU "average network" rail and cast-iron tread-braked wheels. The paper's own pads are 60 MN/m.
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import metrovib
from metrovib.assess import receptance as R, resonance as RS
from metrovib.assess.metrics import record_band_levels
from metrovib.assess.spectra import psd_welch
from metrovib.vehicle.contact import build_contact
from metrovib.track import build_track
from metrovib.vehicle import build_vehicle

try:
    EXAMPLES = Path(__file__).resolve().parents[1]
except NameError:  # sphinx-gallery runs the script from its folder, without __file__
    EXAMPLES = Path.cwd().parent
resilient = metrovib.load_case(EXAMPLES / "delhi_resilient.toml")
PADS = {"paper pads 60 MN/m": 6.0e7, "resilient pads 17 MN/m": 1.7e7}
a = resilient.track.pad.spacing or resilient.track.element_length   # m, fastener spacing (0.6 m)

# %%
# 1-2. Wavelengths and fastener passing
# -------------------------------------
# A wheel at speed v turns a rail wavelength lambda into the frequency f = v / lambda. The FRA
# spectra stop at 1.524 m, so FRA irregularity reaches only v / 1.524 m = 7-9 Hz at 40-50 km/h:
# 35-40 Hz needs wavelengths of v / f = 0.28-0.40 m, the range of short-wave rail roughness. Over
# the discrete fasteners the wheel also meets a stiffness that varies with the period a = 0.6 m:
# f_a = v / a = 18.5-23.1 Hz, and 2 f_a = 37.0-46.3 Hz crosses 35-40 Hz only below 43 km/h.
kmh = np.linspace(30.0, 60.0, 61)
v = kmh / 3.6
for speed in (40.0, 45.0, 50.0):
    vs = speed / 3.6
    print(f"{speed:.0f} km/h: FRA up to {vs / 1.524:.1f} Hz; fa = {vs / a:.1f}, 2fa = {2 * vs / a:.1f} Hz; "
          f"35-40 Hz <- wavelengths {vs / 40:.2f}-{vs / 35:.2f} m")
wavelength_35_40 = (40 / 3.6 / 40, 50 / 3.6 / 35)       # m

# %%
# 3-4. Receptance and the P2 resonance
# ------------------------------------
# The receptance is the rail's displacement per unit harmonic force, from the same matrices as
# the time loop. The P2 resonance is the pole of the contact force per unit roughness
# P / r = 1 / (a_W + 1/k_H + a_R): the unsprung mass (900 kg) bouncing on the Hertz spring
# (linearised at the static load) on the rail.
vehicle = build_vehicle(resilient.vehicle)
law = build_contact(resilient.contact)
p0 = resilient.run.gravity * vehicle.total_mass            # N, static wheel load (quarter car)
k_hertz = float(law.stiffness(law.compression(p0)))        # N/m
x0 = 60.0                                                  # m, mid-track, over a fastener
freqs = np.geomspace(5.0, 500.0, 300)
p2 = {}
fig, (ax_r, ax_p) = plt.subplots(1, 2, figsize=(10, 3.8), layout="constrained")
for name, k_pad in PADS.items():
    track = build_track(resilient.updated({"track.pad.stiffness": k_pad}).track)
    h = R.receptances(track, "rail", x0, freqs, [("rail", x0), ("slab", x0)])
    p2[name] = RS.wheel_track_resonance(track, vehicle, k_hertz, x0)
    line, = ax_r.loglog(freqs, np.abs(h[:, 0]), label=f"{name}: rail point")
    ax_r.loglog(freqs, np.abs(h[:, 1]), ls="--", color=line.get_color(), label=f"{name}: rail → slab")
    ax_p.loglog(p2[name].freqs, np.abs(p2[name].force_per_roughness) / 1e6, color=line.get_color(),
                label=f"{name}: P2 = {p2[name].frequency:.1f} Hz")
    print(f"{name}: P2 = {p2[name].frequency:.1f} Hz (zeta {p2[name].damping_ratio:.2f}), "
          f"static rail stiffness {R.static_stiffness(track, 'rail', x0) / 1e6:.0f} MN/m")
for ax in (ax_r, ax_p):
    ax.axvspan(35, 40, color="#c00000", alpha=0.15, lw=0)
ax_r.set(xlabel="f [Hz]", ylabel="|H| [m/N]", title="Track receptance (shaded: 35-40 Hz)")
ax_p.set(xlabel="f [Hz]", ylabel="|P / r| [N/µm]", title="Contact force per unit roughness")
ax_r.legend(fontsize=7)
ax_p.legend(fontsize=7)
p2_paper = p2["paper pads 60 MN/m"].frequency
p2_resilient = p2["resilient pads 17 MN/m"].frequency

# %%
# The rail-to-slab receptance peaks above 100 Hz (the slab and support on the mortar and the
# HBL): the track's own resonances are far from 35-40 Hz. The P2 resonance is at 55.6 Hz with the
# paper's pads and 37.8 Hz with resilient pads. Which pad stiffness puts P2 in the band?
pads = np.geomspace(8e6, 1e8, 12)
p2_of_pad = [RS.wheel_track_resonance(build_track(resilient.updated({"track.pad.stiffness": k}).track),
                                     vehicle, k_hertz, x0).frequency for k in pads]

fig, (ax_m, ax_k) = plt.subplots(1, 2, figsize=(10, 3.8), layout="constrained")
ax_m.plot(kmh, v / 1.524, label="FRA upper limit v / 1.524 m")
for n in (1, 2, 3):
    ax_m.plot(kmh, n * v / a, ls="--", label=f"{n} × fastener passing" if n > 1 else "fastener passing v / a")
for name, res in p2.items():
    ax_m.axhline(res.frequency, color="k", lw=1.0, ls=":" if "paper" in name else "-", label=f"P2, {name}")
ax_m.axhspan(35, 40, color="#c00000", alpha=0.15, lw=0)
ax_m.axvspan(40, 50, color="0.8", alpha=0.5, lw=0)
ax_m.set(xlabel="train speed [km/h]", ylabel="frequency [Hz]", ylim=(0, 100),
         title="What moves with speed and what does not")
ax_m.legend(fontsize=7, loc="upper left")
ax_k.semilogx(pads / 1e6, p2_of_pad, "o-")
ax_k.axhspan(35, 40, color="#c00000", alpha=0.15, lw=0)
ax_k.set(xlabel="pad stiffness [MN/m]", ylabel="P2 frequency [Hz]", title="P2 against the fastening stiffness")

# %%
# Confirming it in time
# ---------------------
# One run over the resilient track at 45 km/h with FRA + rail and wheel roughness. The
# one-third-octave band of the wheel-rail force that is loudest within 16-80 Hz (above the
# quasi-static part, within the feelable range; the wheels' short-wave roughness makes the force
# louder still at a few hundred Hz, which reaches buildings as ground-borne noise) is where the
# feelable energy goes.
short = resilient.updated({"run.x_end": 30.0, "output.probes": [{"layer": "rail", "x": 25.0},
                                                                 {"layer": "slab", "x": 25.0}]})
run = metrovib.simulate(short)
fs = 1.0 / short.run.dt
force = run["contact_force"][:, 0] - run["contact_force"][:, 0].mean()
bands = record_band_levels(force, fs, ref=1.0)
dynamic = (bands.centres_nominal >= 16.0) & (bands.centres_nominal <= 80.0)
loudest_band = float(bands.centres_nominal[dynamic][np.argmax(bands.level_db[dynamic])])
print(f"loudest band of the wheel-rail force within 16-80 Hz: {loudest_band:g} Hz")

fig, (ax_f, ax_b) = plt.subplots(1, 2, figsize=(10, 3.8), layout="constrained")
f, pxx = psd_welch(force, fs, nperseg=8192)
ok = (f > 5) & (f < 200)
ax_f.semilogy(f[ok], pxx[ok], lw=0.8)
ax_f.axvline(p2_resilient, color="k", label=f"P2 {p2_resilient:.1f} Hz")
for n in (1, 2, 3):
    ax_f.axvline(n * short.run.speed / a, color="0.5", ls=":", lw=0.8)
ax_f.set(xlabel="f [Hz]", ylabel="PSD of P [N²/Hz]", title="Wheel-rail force, 45 km/h (dotted: n f_a)")
ax_f.legend()
k = np.arange(bands.centres_nominal.size)
ax_b.bar(k, bands.level_db, color=["#c00000" if c == loudest_band else "#1f4e79" for c in bands.centres_nominal])
ax_b.set_xticks(k, [f"{c:g}" for c in bands.centres_nominal], rotation=90, fontsize=7)
ax_b.set(xlabel="one-third-octave band [Hz]", ylabel="force level [dB re 1 N]",
         ylim=(np.nanmax(bands.level_db) - 60, np.nanmax(bands.level_db) + 5),
         title="Band levels of the dynamic force")

# %%
# Answer (in this model)
# ----------------------
# 35-40 Hz at 40-50 km/h is not FRA irregularity (at most 9 Hz) and not the slab's own resonance
# (above 100 Hz). It is the P2 resonance of a resiliently fastened track: pads of roughly
# 13-20 MN/m put it at 35-40 Hz at any speed, and short-wave roughness (0.28-0.40 m) and the
# second fastener-passing harmonic excite it. What the ground and the buildings add to the
# measured band lies outside the track model (see the tutorial on criteria and the receivers).
plt.show()
