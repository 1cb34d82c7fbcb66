"""Track forms: rail meshed finer than the fastener bay, floating slab track, Zhai's ballasted
track, sections (transitions) and absorbing ends, checked against closed forms
(/work/shared/docs/track-forms-notes.md §1-3, tolerances from its §7)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from metrovib.errors import CaseError
from metrovib.case.registry import TRACKS

RAIL = dict(E=2.059e11, I=3.217e-5, mass_per_length=60.64)         # EI = 6.624 MN m^2 (notes §3)


def track(**d):
    """Build a track from a plain table (as a case file's [track])."""
    return TRACKS.build(TRACKS.get(d["model"]).params.model_validate(d))


def static_deflection(tr, x, force=1e5):
    f = tr.contact_load_vector(x) * force
    u = spla.spsolve(sp.csc_matrix(tr.K), f)
    return float(tr.interpolation("rail", x).weights @ np.where(tr.interpolation("rail", x).dofs >= 0,
                                                                  u[tr.interpolation("rail", x).dofs], 0.0))


def harmonic(tr, f_hz, load):
    """Steady response ``u`` to the load vector ``load`` at ``f_hz`` (e^{i w t})."""
    w = 2 * np.pi * f_hz
    D = (tr.K - w * w * tr.M + 1j * w * tr.C).tocsc()
    return spla.spsolve(D, load.astype(complex))


# --------------------------------------------------------------------------- rail finer than the bay
def _discrete_rail(n_per_bay, k_pad=6.0e7, damping=0.0, length=36.0):
    a = 0.6
    return track(model="beam", length=length, element_length=a / n_per_bay, rail=RAIL,
                 supports=dict(stiffness=k_pad, damping=damping, spacing=a))


def _variation(tr, x_support=18.0):
    ws = static_deflection(tr, x_support)
    wm = static_deflection(tr, x_support + 0.3)
    return ws, wm, (wm - ws) / ws


def test_mid_bay_variation_converges_with_elements_per_bay():
    """Notes §3: exact (mid - support)/support = +1.33 % (60 MN/m pads, 0.6 m, 100 kN); one element
    per bay gives the wrong sign (-1.12 %); from two elements per bay within 0.05 points."""
    ws_ref, wm_ref, ref = _variation(_discrete_rail(24))
    assert ws_ref == pytest.approx(0.6936e-3, rel=2e-3) and wm_ref == pytest.approx(0.7029e-3, rel=2e-3)
    assert ref * 100 == pytest.approx(1.33, abs=0.01)
    one = _variation(_discrete_rail(1))[2]
    assert one * 100 == pytest.approx(-1.12, abs=0.02)                 # the reversed sign of 1 el/bay
    for n in (2, 4):
        assert abs(_variation(_discrete_rail(n))[2] - ref) * 100 < 0.05


def test_support_spacing_keeps_todays_mesh_bit_identical():
    """spacing = element_length is today's model: identical matrices."""
    base = dict(model="beam", length=12.0, element_length=0.6, rail=RAIL)
    a = track(**base, supports=dict(stiffness=6e7, damping=1e4))
    b = track(**base, supports=dict(stiffness=6e7, damping=1e4, spacing=0.6))
    for m in ("M", "C", "K"):
        assert (getattr(a, m) != getattr(b, m)).nnz == 0
    assert a.fastener_spacing == b.fastener_spacing == 0.6


def _peak(tr, x, lo, hi):
    """Frequency [Hz] of the maximum of |rail point receptance| at ``x`` in [lo, hi] (refined)."""
    def mag(f):
        u = harmonic(tr, f, tr.contact_load_vector(x))
        return abs(tr.contact_load_vector(x) @ u)
    fs = np.linspace(lo, hi, 121)
    for _ in range(3):
        m = [mag(f) for f in fs]
        i = int(np.argmax(m))
        fs = np.linspace(fs[max(i - 1, 0)], fs[min(i + 1, fs.size - 1)], 21)
    return float(fs[np.argmax([mag(f) for f in fs])])


def test_pinned_pinned_frequency_from_receptance():
    """Notes §3: EB f_pp = (pi / 2a^2) sqrt(EI/m) = 1442 Hz at 0.6 m: the mid-bay point receptance
    peaks there (the mode has its nodes at the supports); <= 0.5 % with 4 and 2 el/bay (notes:
    1.0003, 1.0039), ~11 % high with one element per bay (notes: 1.110)."""
    exact = np.pi / (2 * 0.6 ** 2) * np.sqrt(RAIL["E"] * RAIL["I"] / RAIL["mass_per_length"])
    assert exact == pytest.approx(1442, abs=1)
    for n in (4, 2):
        f = _peak(_discrete_rail(n, damping=2e3, length=12.0), 6.3, 1350, 1550)
        assert abs(f / exact - 1) < 0.005
    f1 = _peak(_discrete_rail(1, damping=2e3, length=12.0), 6.3, 1500, 1700)
    assert f1 / exact == pytest.approx(1.110, abs=0.01)


@pytest.mark.parametrize("key, value, message", [
    ("supports", dict(stiffness=6e7, spacing=0.5),
     "supports.spacing: 0.5 m is not an integer multiple of track.element_length = 0.3 m"),
])
def test_bad_spacing_is_one_clear_error(key, value, message):
    from metrovib.case.config import case_from_dict
    import tomllib
    from pathlib import Path
    data = tomllib.loads((Path(__file__).parents[1] / "examples" / "bench_winkler_static.toml").read_text())
    data["track"] = dict(model="beam", length=12.0, element_length=0.3, rail=RAIL, **{key: value})
    with pytest.raises(CaseError) as err:
        case_from_dict(data)
    assert message in str(err.value)


# --------------------------------------------------------------------------- floating slab track
SLAB = dict(E=3.5e10, I=3.0 * 0.35 ** 3 / 12 / 2, mass_per_length=2150.0)    # 3.0 x 0.35 m, per rail


def chain_transfer(f_hz, m_r, kp, m_s, kb):
    """Notes §1 check 2: F_T/F of the wavenumber-0 chain rail / pad / slab / bearing (per metre,
    complex stiffnesses)."""
    w2 = (2 * np.pi * np.asarray(f_hz)) ** 2
    return kb * kp / ((kp - w2 * m_r) * (kp + kb - w2 * m_s) - kp ** 2)


def test_chain_formula_reproduces_the_notes_insertion_loss():
    """The closed form itself (hysteretic example of notes §1): IL 6.7/17.0/29.6/41.9/53.9 dB."""
    f = np.array([10, 16, 31.5, 63, 125.0])
    kp, kb = 1e8 * (1 + 0.25j), 2.76e6 * (1 + 0.1j)
    w2 = (2 * np.pi * f) ** 2
    il = 20 * np.log10(np.abs((kp / (kp - w2 * 60.64)) / chain_transfer(f, 60.64, kp, 2150.0, kb)))
    assert il == pytest.approx([6.7, 17.0, 29.6, 41.9, 53.9], abs=0.1)


def _fst(support, **over):
    d = dict(model="floating_slab", length=60.0, element_length=0.3, rail=RAIL, ends="free",
             pad=dict(stiffness=6e7, damping=4e4, spacing=0.6), slab=dict(SLAB), **support)
    d.update(over)
    return track(**d)


def _uniform_pad_load(tr, a=0.6):
    """Point loads a [N] at every pad (half at the two end pads): 1 N/m of track."""
    f = np.zeros(tr.n_dof)
    xs = np.arange(0.0, tr.length + 1e-9, a)
    for x in xs:
        f += (a / 2 if x in (xs[0], xs[-1]) else a) * tr.contact_load_vector(x)
    return f, tr.length


@pytest.mark.parametrize("support, kb, cb", [
    (dict(mat=dict(stiffness=2.76e6, damping=2.0e4)), 2.76e6, 2.0e4),
    (dict(bearing=dict(stiffness=6.9e6, damping=7.5e4, spacing=1.2)), 6.9e6 / 1.2, 7.5e4 / 1.2),
])
def test_fst_total_base_force_matches_the_wavenumber0_chain(support, kb, cb):
    """A uniform harmonic line load on a free-free FST: the total force into the invert against the
    k = 0 chain (per metre), within 1 dB below 100 Hz (notes §7.1); measured < 0.1 dB."""
    from metrovib.model.observers import build_observers
    tr = _fst(support)
    obs = build_observers(tr, [])
    f, L = _uniform_pad_load(tr)
    worst = 0.0
    for fr in (3.0, 5.0, 8.0, 12.5, 20.0, 31.5, 50.0, 80.0, 100.0):
        w = 2 * np.pi * fr
        u = harmonic(tr, fr, f)
        ft = (obs.K[0] @ u + 1j * w * (obs.C[0] @ u))[0] / L
        ch = chain_transfer(fr, 60.64, (6e7 + 1j * w * 4e4) / 0.6, 2150.0, kb + 1j * w * cb)
        worst = max(worst, abs(20 * np.log10(abs(ft) / abs(ch))))
    assert worst < 1.0
    assert worst < 0.2          # the measured agreement (end pad + local slab bending ~ 1 %)


def _slab_only(tr):
    """Slab DOFs' sub-matrices (the rail decoupled by a 1 N/m pad)."""
    d = np.unique(np.concatenate([tr.element_dofs["slab"].ravel()]))
    d = d[d >= 0]
    return tr.K[d][:, d].tocsc(), tr.M[d][:, d].tocsc()


@pytest.mark.parametrize("seg, f1", [(6.0, 39.0), (12.0, 12.5)])
def test_free_free_modes_of_precast_slabs_on_a_mat(seg, f1):
    """Notes §1 check 3: f_n = sqrt(k'/m' + EI beta_n^4/m') / 2 pi with beta_n L = 4.730, 7.853;
    bounce and pitch at f0 = 8 Hz; within 0.5 %."""
    m = 3.0 * 0.35 * 2400.0                                    # 2400 kg/m^3 concrete
    k = m * (2 * np.pi * 8.0) ** 2
    slab = dict(E=3.5e10, I=3.0 * 0.35 ** 3 / 12, mass_per_length=m, segment_length=seg)
    tr = track(model="floating_slab", length=3 * seg, element_length=0.2, rail=RAIL, ends="free",
               pad=dict(stiffness=1.0, spacing=0.6), slab=slab, mat=dict(stiffness=k))
    K, M = _slab_only(tr)
    w2 = spla.eigsh(K, k=12, M=M, sigma=0.0, return_eigenvectors=False)
    f = np.unique(np.round(np.sqrt(np.sort(w2)) / (2 * np.pi), 6))
    EI = 3.5e10 * slab["I"]
    exact = [np.sqrt(k / m + EI * (b / seg) ** 4 / m) / (2 * np.pi) for b in (4.730, 7.853)]
    assert exact[0] == pytest.approx(f1, abs=0.1)
    groups = [f[np.abs(f - x) < 0.05 * x] for x in [8.0] + exact]
    assert all(g.size for g in groups)
    assert np.max(np.abs(groups[0] / 8.0 - 1)) < 0.005                   # bounce, pitch
    for g, x in zip(groups[1:], exact):
        assert np.max(np.abs(g / x - 1)) < 0.005


def test_fst_bounce_frequency_is_sqrt_k_over_m():
    """Precast slabs on bearings: the lowest modes are the slabs' bounce on their bearings,
    f0 = sqrt(k'/(m_slab + m_rail)) / 2 pi (the pads are ~10x stiffer: the rail rides along)."""
    tr = _fst(dict(bearing=dict(stiffness=6.9e6, damping=0.0, spacing=1.2)),
              slab=dict(SLAB, segment_length=6.0), ends="simply_supported")
    w2 = spla.eigsh(tr.K.tocsc(), k=3, M=tr.M.tocsc(), sigma=0.0, return_eigenvectors=False)
    f0 = np.sqrt(6.9e6 / 1.2 / (2150.0 + 60.64)) / (2 * np.pi)
    assert f0 == pytest.approx(8.12, abs=0.01)
    assert np.sqrt(np.min(w2)) / (2 * np.pi) == pytest.approx(f0, rel=0.01)


def test_segmented_slab_has_free_joints_and_a_narrow_band():
    """At a joint the two slab ends move independently (no shear or moment transfer); the rail
    stays contiguous; the half bandwidth stays that of a 2-layer track."""
    from metrovib.engine.banded import half_bandwidth
    tr = _fst(dict(bearing=dict(stiffness=6.9e6, spacing=1.2)), slab=dict(SLAB, segment_length=6.0))
    cont = _fst(dict(bearing=dict(stiffness=6.9e6, spacing=1.2)))
    assert tr.n_dof == cont.n_dof + 2 * 9                               # 9 joints, 2 extra DOFs each
    assert half_bandwidth(tr.M, tr.C, tr.K) <= half_bandwidth(cont.M, cont.C, cont.K) + 2
    e = tr.element_dofs["slab"]
    assert set(e[19, 2:]).isdisjoint(e[20, :2])                         # joint at x = 6 m (node 20)
    assert np.all(tr.contact_mesh().dofs[1:-1] >= 0)


# --------------------------------------------------------------------------- ballasted (Zhai)
ZHAI = dict(model="ballasted", rail=RAIL, pad=dict(stiffness=6.5e7, damping=7.5e4, spacing=0.6),
            sleeper=dict(mass=125.5),
            ballast=dict(mass=531.4, stiffness=137.75e6, damping=5.88e4),
            subgrade=dict(stiffness=77.5e6, damping=3.115e4))


def test_zhai_cut_on_frequencies():
    """Notes §2: the wavenumber-0 chain rail*a / pad / sleeper / ballast / subgrade has cut-ons at
    52.2, 157.1, 262.7 Hz (TTB-2D set); the peaks of the total base force under a uniform load on a
    free-free model, lightly damped, within 2 % (notes §7.3)."""
    from metrovib.model.observers import build_observers
    d = {**ZHAI, "length": 36.0, "element_length": 0.3, "ends": "free",
         "pad": dict(stiffness=6.5e7, damping=500.0, spacing=0.6), "subgrade": dict(stiffness=77.5e6, damping=500.0),
         "ballast": dict(mass=531.4, stiffness=137.75e6, damping=500.0, shear_stiffness=7.8e7, shear_damping=0.0)}
    tr = track(**d)
    obs = build_observers(tr, [])
    f, L = _uniform_pad_load(tr)
    fs = np.arange(30.0, 320.0, 0.5)
    mag = np.array([abs((obs.K[0] @ harmonic(tr, x, f))[0]) for x in fs])
    is_peak = np.r_[False, (mag[1:-1] > mag[:-2]) & (mag[1:-1] > mag[2:]), False]
    # the chain itself
    m = np.diag([60.64 * 0.6, 125.5, 531.4])
    k = np.array([[6.5e7, -6.5e7, 0], [-6.5e7, 6.5e7 + 137.75e6, -137.75e6], [0, -137.75e6, 137.75e6 + 77.5e6]])
    chain = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(m, k)).real)) / (2 * np.pi)
    assert chain == pytest.approx([52.2, 157.1, 262.7], abs=0.1)
    for fc in chain:                        # the strongest peak within +-5 % of each cut-on, within 2 %
        near = is_peak & (np.abs(fs / fc - 1) < 0.05)
        assert np.any(near)
        f_peak = fs[near][np.argmax(mag[near])]
        assert abs(f_peak / fc - 1) < 0.02


def test_ballasted_static_stiffness_vs_series_chain():
    """Without shear coupling the sleepers act as a Winkler bed of the series stiffness per metre,
    k' = 1/(1/k_p + 1/k_b + 1/k_f)/a: point stiffness 2 k'^(3/4) (4 EI)^(1/4) = 81.3 MN/m (notes §2);
    the discrete model over a sleeper within 2 % (the mid-bay variation is ~1 %). Shear coupling
    stiffens the track."""
    ks = 1 / (1 / 6.5e7 + 1 / 137.75e6 + 1 / 77.5e6) / 0.6
    winkler = 2 * ks ** 0.75 * (4 * RAIL["E"] * RAIL["I"]) ** 0.25
    assert winkler == pytest.approx(81.3e6, rel=2e-3)
    base = {**ZHAI, "length": 36.0, "element_length": 0.15}
    k0 = 1e5 / static_deflection(track(**base), 18.0)
    assert abs(k0 / winkler - 1) < 0.02
    sheared = {**base, "ballast": dict(ZHAI["ballast"], shear_stiffness=7.8e7)}
    assert 1e5 / static_deflection(track(**sheared), 18.0) > 1.02 * k0


# --------------------------------------------------------------------------- metrovib check
def test_decay_length_below_cut_on_is_the_winkler_length():
    """Far below cut-on a beam on a Winkler bed decays as exp(-beta x), beta = (k/4EI)^(1/4)."""
    from metrovib.track.mesh_checks import decay_lengths
    d = dict(model="beam", length=30.0, element_length=0.3, rail=RAIL, foundation=dict(stiffness=5e7))
    tr = track(**d)
    p = TRACKS.get("beam").params.model_validate(d)
    ld, f = decay_lengths(tr, p, freqs=[0.01])["rail"]
    assert ld == pytest.approx((4 * RAIL["E"] * RAIL["I"] / 5e7) ** 0.25, rel=1e-6)


def test_check_warns_on_one_element_per_bay_and_end_reflections():
    from pathlib import Path
    import metrovib
    from metrovib.model import build_model
    from metrovib.track.mesh_checks import end_reflection_rows, mesh_warnings
    case = metrovib.load_case(Path(__file__).parents[1] / "examples" / "paper_40ms.toml")
    model = build_model(case)
    (w,) = mesh_warnings(case, model.track)
    assert "one element per fastener bay" in w and "66.7 Hz" in w
    fine = case.updated({"track.element_length": 0.3, "track.pad.spacing": 0.6})
    assert mesh_warnings(fine, build_model(fine).track) == []
    rows, warns = end_reflection_rows(case, model.track, model.vehicle)
    assert [r[0] for r in rows] == ["rail", "slab", "base"]
    assert any('ends = "absorbing"' in x for x in warns)


# --------------------------------------------------------------------------- presets, example
@pytest.mark.parametrize("name, f0", [("fst_steel_spring", 7.3), ("fst_elastomer_mat", 15.1)])
def test_fst_presets_have_their_stated_bounce_frequency(name, f0):
    """f0 = sqrt(k'/(m_slab + m_rail)) / 2 pi of the preset, and the model's lowest slab mode on a
    precast 6 m slab version (free-free segments bounce at f0) within 1 %."""
    from metrovib.case.presets import apply_track_presets
    d = apply_track_presets({"preset": name, "length": 36.0, "ends": "free"})
    sup = d.get("bearing") or d["mat"]
    kp = sup["stiffness"] / sup.get("spacing", 1.0)
    m = d["slab"]["mass_per_length"] + d["rail"]["mass_per_length"]
    assert np.sqrt(kp / m) / (2 * np.pi) == pytest.approx(f0, abs=0.05)
    d["slab"] = dict(d["slab"], segment_length=6.0)
    if "bearing" in d:
        d["bearing"] = dict(d["bearing"], damping=0.0)
    tr = track(**d)
    w2 = spla.eigsh(tr.K.tocsc(), k=2, M=tr.M.tocsc(), sigma=0.0, return_eigenvectors=False)
    assert np.sqrt(np.min(w2)) / (2 * np.pi) == pytest.approx(f0, rel=0.01)


def test_track_preset_in_a_case_and_unknown_preset():
    from metrovib.case.config import case_from_dict
    import tomllib
    from pathlib import Path
    data = tomllib.loads((Path(__file__).parents[1] / "examples" / "paper_40ms.toml").read_text())
    data["track"] = {"preset": "zhai_ballasted", "length": 120.0}
    data["output"]["probes"] = [{"layer": "sleeper", "x": 60.0}]
    case = case_from_dict(data)
    assert case.track.model == "ballasted" and case.track.ballast.shear_stiffness == 7.8e7
    data["track"] = {"preset": "fst_nonsense", "length": 120.0}
    with pytest.raises(CaseError, match="track.preset: 'fst_nonsense' is not a known track preset; allowed: "
                                        "'fst_steel_spring'"):
        case_from_dict(data)


def test_mitigation_example_quick(mitigation_quick):
    """examples/mitigation_fst.py in its smoke-test mode: above ~3 f0 both floating slabs isolate
    (IL > 10 dB in the 40-80 Hz bands), around f0 they amplify."""
    centres, levels, il = mitigation_quick          # main(quick=True), run once (tests/conftest.py)
    band = (centres >= 40) & (centres <= 80)
    for name in ("FST steel springs", "FST elastomer mat"):
        assert np.all(il[name][band] > 10.0)
    assert np.min(il["FST elastomer mat"][(centres >= 12.5) & (centres <= 16)]) < -5.0
    assert np.all(il["slab3, stiff pads"] == 0.0)


# --------------------------------------------------------------------------- Timoshenko rail
G_RAIL, A_RAIL, KAPPA = 2.059e11 / 2.6, 7.745e-3, 0.5329                 # CHN60, notes §3 (nu = 0.3)
TIMO_RAIL = dict(RAIL, theory="timoshenko", shear_modulus=G_RAIL, shear_coefficient=KAPPA, area=A_RAIL)


def test_timoshenko_element_properties():
    """Rigid translation and rotation give no force; the translational mass sums to rhoA l;
    phi -> 0 gives the Euler–Bernoulli matrices and the Hermite shape functions."""
    from metrovib.fem import elements as B
    l, EI, kga = 0.15, 6.62e6, KAPPA * G_RAIL * A_RAIL
    K = B.timoshenko_stiffness(EI, kga, l)
    assert np.allclose(K @ [1, 0, 1, 0], 0, atol=1e-6) and np.allclose(K @ [0, 1, l, 1], 0, atol=1e-6)
    phi = B.shear_parameter(EI, kga, l)
    assert phi > 0.5                                                       # shear matters at this size
    M = B.timoshenko_mass(60.64, 0.0, phi, l)
    assert np.array([1, 0, 1, 0]) @ M @ np.array([1, 0, 1, 0]) == pytest.approx(60.64 * l)
    assert np.allclose(B.timoshenko_mass(60.64, 0.0, 0.0, l), B.beam_mass(60.64, l))
    assert np.allclose(B.timoshenko_stiffness(EI, 1e30, l), B.beam_stiffness(EI, l))
    xi = np.linspace(0, 1, 7)
    assert np.allclose(B.timoshenko_shape(xi, l, 0.0), B.hermite_shape(xi, l))
    N = B.timoshenko_shape(xi, l, phi)
    assert np.allclose(N[:, 0] + N[:, 2], 1.0)                             # rigid translation
    h = 1e-6
    dN = (B.timoshenko_shape(0.4 + h, l, phi) - B.timoshenko_shape(0.4 - h, l, phi)) / (2 * h * l)
    assert np.allclose(dN, B.timoshenko_shape_dx(0.4, l, phi), rtol=1e-6, atol=1e-8)


def test_timoshenko_pinned_pinned_frequency_vs_dispersion_relation():
    """Notes §3: CHN60 (kappa 0.5329) at 0.6 m: Timoshenko 1129 Hz, Euler–Bernoulli 1442 Hz (28 %
    higher). The SS-span root of the Timoshenko dispersion relation at k = pi/a against the mid-bay
    receptance peak, within 0.5 % with 8 el/bay (measured 1131.7 Hz; 4 el/bay 0.9 % high)."""
    m, EI = RAIL["mass_per_length"], RAIL["E"] * RAIL["I"]
    rho_i, kga, k = m * RAIL["I"] / A_RAIL, KAPPA * G_RAIL * A_RAIL, np.pi / 0.6
    a, b, c = rho_i * m / kga, -(m + (rho_i + EI * m / kga) * k * k), EI * k ** 4
    exact = np.sqrt((-b - np.sqrt(b * b - 4 * a * c)) / (2 * a)) / (2 * np.pi)
    assert exact == pytest.approx(1129, abs=1)
    tr = track(model="beam", length=12.0, element_length=0.075, rail=TIMO_RAIL,
               supports=dict(stiffness=6e7, damping=2e3, spacing=0.6))
    f = _peak(tr, 6.3, 1000, 1300)
    assert abs(f / exact - 1) < 0.005
    eb = _peak(_discrete_rail(4, damping=2e3, length=12.0), 6.3, 1350, 1550)
    assert eb / f == pytest.approx(1442 / 1129, rel=0.01)


def test_timoshenko_needs_its_shear_data():
    with pytest.raises(Exception, match="shear_modulus: required with theory = 'timoshenko'"):
        track(model="beam", length=12.0, element_length=0.3, rail=dict(RAIL, theory="timoshenko"))
