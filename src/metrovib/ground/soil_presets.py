"""Named parameter sets for the tunnel-soil model, with their sources.

``CLASSIC_*``: the tunnel and soil of Forrest & Hunt's PiP studies as recalled in the ground notes
(§2, flagged [U] there: recalled, not read in the paper): a 3 m radius, 0.25 m concrete lining;
soil E = 550 MPa, nu = 0.44, rho = 2000 kg/m^3, which gives exactly c_p = 944 m/s and
c_s = 309 m/s; soil loss factor 0.1. The thick variant is the annulus 2.875-3.125 m of the same
wall. Plain dicts, to be validated by the schemas.
"""

from __future__ import annotations

__all__ = ["CLASSIC_SOIL", "CLASSIC_THIN", "CLASSIC_THICK"]

CLASSIC_SOIL = dict(model="full_space", E=550e6, poisson=0.44, density=2000.0, loss_factor=0.1)
CLASSIC_THIN = dict(model="pip_thin", radius=3.0, thickness=0.25, E=50e9, poisson=0.3, density=2500.0)
CLASSIC_THICK = dict(CLASSIC_THIN, model="pip_thick", radius=2.875)
