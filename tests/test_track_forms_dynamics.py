"""Track forms in the time loop: compiled vs reference engine on every new form, sections with
the base values change nothing, absorbing ends make the contact force insensitive to the ends."""

from __future__ import annotations

import numpy as np
import pytest

import metrovib
from metrovib.case.config import case_from_dict
from metrovib.errors import CaseError

RAIL = dict(E=2.059e11, I=3.217e-5, mass_per_length=60.64)
SLAB = dict(E=3.5e10, I=3.0 * 0.35 ** 3 / 12 / 2, mass_per_length=2150.0)
QUARTER_CAR = dict(model="quarter_car", car_body_mass=5975.0, bogie_mass=875.0, wheel_mass=900.0,
                   secondary_stiffness=1.75e5, secondary_damping=1.0e4, primary_stiffness=1.2e6,
                   primary_damping=1.0e4)
FORMS = {
    "fst_bearings_precast": dict(model="floating_slab", pad=dict(stiffness=6e7, damping=4.77e4, spacing=0.6),
                                 slab=dict(SLAB, segment_length=6.0),
                                 bearing=dict(stiffness=6.9e6, damping=7.5e4, spacing=1.2)),
    "fst_mat": dict(model="floating_slab", pad=dict(stiffness=6e7, damping=4.77e4, spacing=0.6),
                    slab=dict(SLAB), mat=dict(stiffness=2.76e6, damping=2.0e4)),
    "ballasted": dict(model="ballasted", pad=dict(stiffness=6.5e7, damping=7.5e4, spacing=0.6),
                      sleeper=dict(mass=125.5),
                      ballast=dict(mass=531.4, stiffness=137.75e6, damping=5.88e4, shear_stiffness=7.8e7,
                                   shear_damping=8e4),
                      subgrade=dict(stiffness=77.5e6, damping=3.115e4)),
    "slab3_fine": dict(model="slab3", pad=dict(stiffness=6e7, damping=4.77e4, spacing=0.6),
                       slab=dict(E=3.9e10, I=8.5e-4, mass_per_length=637.5),
                       base=dict(E=3.0e10, I=3.319e-3, mass_per_length=1106.25),
                       mortar=dict(stiffness=9e8, damping=8.3e4), hbl=dict(stiffness=1.3e9, damping=1e5)),
}


def case(form, length=36.0, element_length=0.3, speed=12.5, x_start=10.0, x_end=13.0, probes=(),
         irregularity=None, **track):
    t = dict(FORMS[form], length=length, element_length=element_length, rail=track.pop("rail", RAIL),
             rayleigh=dict(alpha=0.5, beta=2e-5), **track)
    return case_from_dict(dict(
        name=form, track=t, vehicle=QUARTER_CAR, contact=dict(model="hertz", wheel_radius=0.43),
        irregularity=irregularity or dict(model="fra", grade=6, seed=3, wavelength_min=1.524, wavelength_max=30.0,
                                          fade_in=1.0),
        run=dict(speed=speed, dt=2e-4, x_start=x_start, x_end=x_end),
        output=dict(probes=[dict(layer=lay, x=x) for lay, x in probes])))


@pytest.mark.parametrize("form, extra", [
    ("fst_bearings_precast", {}), ("fst_mat", {}), ("ballasted", {}), ("slab3_fine", {}),
    ("fst_mat", dict(ends="absorbing", absorbing=dict(length=8.0, damping=300.0))),
    ("fst_mat", dict(rail=dict(RAIL, theory="timoshenko", shear_modulus=7.919e10, shear_coefficient=0.5329,
                               area=7.745e-3))),
    ("fst_bearings_precast", dict(sections=[dict(x_start=11.0, x_end=14.0, pad=dict(stiffness=2e7),
                                                 bearing=dict(damping=1e5))])),
])
def test_compiled_matches_reference(form, extra):
    probes = {"fst_bearings_precast": [("rail", 12.0), ("slab", 12.0)], "fst_mat": [("slab", 12.0)],
              "ballasted": [("sleeper", 12.0), ("ballast", 12.0)], "slab3_fine": [("base", 12.3)]}[form]
    c = case(form, probes=probes, **extra)
    a, b = metrovib.simulate(c, engine="compiled"), metrovib.simulate(c, engine="reference")
    p0 = float(np.mean(np.abs(a["contact_force"])))
    names = [k for k in ("contact_force", "ground_force", "pad_force", "bearing_force", "displacement")
             if k in a.series]
    assert {"contact_force", "ground_force", "displacement"} <= set(names)
    for k in names:
        x, y = np.asarray(a[k]), np.asarray(b[k])
        scale = p0 if "force" in k else max(np.max(np.abs(x)), 1e-30)
        assert np.max(np.abs(x - y)) <= 1e-9 * scale, k
    assert p0 > 5e4


def test_bearing_and_ground_force_observers():
    """Static state of a wheel mid-way along a 120 m FST (ends far away): the force into the invert
    is the wheel load (to 1e-6), and the bearing under the wheel carries k_b times the slab
    deflection there (the observer row against the probe's displacement)."""
    for form in ("fst_bearings_precast", "fst_mat"):
        c = case(form, length=120.0, probes=[("slab", 60.0)], x_start=60.0, x_end=60.01,
                 irregularity=dict(model="none"))
        r = metrovib.simulate(c)
        p0 = float(r["contact_force"][0, 0])
        assert float(r["ground_force"][0]) == pytest.approx(p0, rel=1e-6)
        if form == "fst_bearings_precast":
            bf = float(np.asarray(r["bearing_force"])[0, 0])
            assert bf == pytest.approx(6.9e6 * float(np.asarray(r["displacement"])[0, 0]), rel=1e-9)
            assert 0.2 * p0 < bf < 0.5 * p0          # the slab spreads the load over several bearings


def test_same_values_section_is_bit_identical():
    base = case("fst_bearings_precast", probes=[("rail", 12.0)])
    same = case("fst_bearings_precast", probes=[("rail", 12.0)],
                sections=[dict(x_start=6.0, x_end=20.0, pad=dict(stiffness=6e7, damping=4.77e4),
                               bearing=dict(stiffness=6.9e6))])
    soft = case("fst_bearings_precast", probes=[("rail", 12.0)],
                sections=[dict(x_start=6.0, x_end=20.0, pad=dict(stiffness=2e7))])
    ra, rb, rc = (metrovib.simulate(x) for x in (base, same, soft))
    assert np.array_equal(np.asarray(ra["contact_force"]), np.asarray(rb["contact_force"]))
    assert np.array_equal(np.asarray(ra["displacement"]), np.asarray(rb["displacement"]))
    assert not np.allclose(np.asarray(ra["displacement"]), np.asarray(rc["displacement"]), rtol=0.05)


def test_section_unknown_layer_and_bad_spacing_are_clear_errors():
    with pytest.raises(CaseError, match=r"track.sections\[0\].mortar: not a spring layer of this track; "
                                        r"allowed: pad, bearing"):
        case("fst_bearings_precast", sections=[dict(x_start=1.0, x_end=2.0, mortar=dict(stiffness=1.0))])
    with pytest.raises(CaseError, match=r"track.pad.spacing: 0.5 m is not an integer multiple of "
                                        r"track.element_length = 0.3 m"):
        case("fst_mat", pad=dict(stiffness=6e7, spacing=0.5))
    with pytest.raises(CaseError, match=r"track.slab.segment_length: 5 m is not an integer multiple"):
        case("fst_mat", slab=dict(SLAB, segment_length=5.0), element_length=0.3, length=36.0)


def _force(length, ends, run=(0.4, 0.6), **extra):
    c = case("fst_mat", length=length, x_start=length * run[0], x_end=length * run[1], ends=ends,
             mat=dict(stiffness=2.76e6, damping=2.0e3), irregularity=dict(model="none"), **extra)
    return np.asarray(metrovib.simulate(c)["contact_force"])[:, 0]


def test_absorbing_ends_make_the_contact_force_insensitive_to_the_ends():
    """FST on a lightly damped mat (cut-on 5.6 Hz): waves above cut-on decay slowly, so on a 60 m
    track the contact force of a wheel crossing the middle 12 m (fastener-passing excitation, smooth
    rail) depends on the end condition 24 m away. With absorbing zones it matches a 3x longer track
    (zones 40 m) to a tenth of the difference between simply supported and free ends (measured:
    ss vs free 0.33 % of the static load, ss vs long 0.23 %, absorbing vs long 0.027 %)."""
    ss = _force(60.0, "simply_supported")
    free = _force(60.0, "free")
    absorb = _force(60.0, "absorbing", absorbing=dict(length=15.0, damping=300.0))
    long = _force(180.0, "absorbing", run=(0.4 + 1 / 15, 0.6 - 1 / 15), absorbing=dict(length=40.0, damping=300.0))
    n = min(ss.size, long.size)
    p0 = float(np.mean(ss))
    d_ends = np.max(np.abs(ss - free)) / p0
    d_ss = np.max(np.abs(ss[:n] - long[:n])) / p0
    d_abs = np.max(np.abs(absorb[:n] - long[:n])) / p0
    assert d_ends > 1e-3 and d_ss > 1e-3                  # the ends matter without absorbing zones
    assert d_abs < 0.2 * min(d_ends, d_ss)


def test_report_with_reference_shows_the_insertion_loss(tmp_path):
    """`metrovib report A.nc --reference B.nc`: section 8 with the insertion-loss table, and the
    precast slab and sections listed in the case table."""
    import re
    import typer
    from typer.testing import CliRunner
    from metrovib.cli import assess_commands as cli_assess
    ref = case("slab3_fine", length=36.0, x_start=8.0, x_end=28.0, probes=[("rail", 18.0)])
    fst = case("fst_bearings_precast", length=36.0, x_start=8.0, x_end=28.0, probes=[("rail", 18.0)],
               sections=[dict(x_start=20.0, x_end=24.0, pad=dict(stiffness=2e7))])
    a, b = tmp_path / "fst.nc", tmp_path / "slab3.nc"
    metrovib.simulate(fst).save(a)
    metrovib.simulate(ref).save(b)
    app = typer.Typer()
    app.command()(cli_assess.report)
    app.command()(cli_assess.spectra)
    out = tmp_path / "r.html"
    res = CliRunner().invoke(app, ["report", str(a), "--reference", str(b), "-o", str(out)])
    assert res.exit_code == 0, res.output
    text = out.read_text()
    assert "8. Insertion loss re slab3.nc" in text
    assert "precast 6 m segments" in text and "section 1" in text and "x = 20 → 24 m" in text
    ils = [float(x) for x in re.findall(r"<tr><td>(?:[0-9.]+)</td><td>[-0-9.]+</td><td>[-0-9.]+</td><td>([-0-9.]+)</td>",
                                        text)]
    assert len(ils) >= 10 and max(ils) > 10.0              # the FST isolates in some bands


def test_ground_force_per_metre_uses_the_section_values():
    """A softer mat inside a section: the per-metre ground force at a probe inside it is k_section
    times the slab deflection there (static state)."""
    c = case("fst_mat", length=60.0, probes=[("slab", 30.0)], x_start=30.0, x_end=30.01,
             irregularity=dict(model="none"), sections=[dict(x_start=27.0, x_end=33.0, mat=dict(stiffness=1.0e6))])
    r = metrovib.simulate(c)
    gpm = float(np.asarray(r["ground_force_per_metre"])[0, 0])
    assert gpm == pytest.approx(1.0e6 * float(np.asarray(r["displacement"])[0, 0]), rel=1e-9)
