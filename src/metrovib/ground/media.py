"""Complex (hysteretic) elastic media: Lamé moduli and body-wave wavenumbers at one frequency.

Hysteretic damping by the correspondence principle: ``lambda* = lambda (1 + i eta)``,
``mu* = mu (1 + i eta)`` with time factor ``exp(+i omega t)``, so that ``k_p^2 = rho omega^2 /
(lambda* + 2 mu*)`` and ``k_s^2 = rho omega^2 / mu*`` have negative imaginary parts and the radial
wavenumbers ``alpha = sqrt(xi^2 - k_p^2)``, ``beta = sqrt(xi^2 - k_s^2)`` (numpy's principal
square root) have ``Re >= 0``: outgoing and decaying waves (ground notes §1, §5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Medium", "soil_medium", "lining_medium"]


@dataclass(frozen=True)
class Medium:
    """An isotropic elastic medium with complex Lamé moduli.

    Attributes
    ----------
    lam, mu : complex
        Complex Lamé moduli lambda*, mu* [Pa].
    rho : float
        Density [kg/m^3].
    """

    lam: complex
    mu: complex
    rho: float

    @classmethod
    def from_moduli(cls, E, nu, rho, eta=0.0):
        """Medium from Young's modulus ``E`` [Pa], Poisson's ratio ``nu``, density ``rho`` [kg/m^3]
        and loss factor ``eta`` [-]."""
        mu = E / (2.0 * (1.0 + nu))
        lam = E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
        return cls(complex(lam * (1 + 1j * eta)), complex(mu * (1 + 1j * eta)), float(rho))

    def kp2(self, omega):
        """Squared compression wavenumber k_p^2 = rho omega^2 / (lambda* + 2 mu*) [1/m^2]."""
        return self.rho * omega ** 2 / (self.lam + 2.0 * self.mu)

    def ks2(self, omega):
        """Squared shear wavenumber k_s^2 = rho omega^2 / mu* [1/m^2]."""
        return self.rho * omega ** 2 / self.mu

    def radial_wavenumbers(self, xi, omega):
        """``alpha, beta = sqrt(xi^2 - k_p^2), sqrt(xi^2 - k_s^2)``, principal branch (Re >= 0).

        Parameters
        ----------
        xi : array_like, shape (m,)
            Axial wavenumbers [1/m].
        omega : float
            Angular frequency [rad/s], > 0.
        """
        xi2 = np.asarray(xi, dtype=float) ** 2
        return np.sqrt(xi2 - self.kp2(omega) + 0j), np.sqrt(xi2 - self.ks2(omega) + 0j)


def soil_medium(soil) -> Medium:
    """:class:`Medium` of a :class:`~metrovib.ground.ground_params.SoilParams`."""
    mu = soil.shear_modulus
    lam = soil.lame_lambda
    eta = soil.loss_factor
    return Medium(complex(lam * (1 + 1j * eta)), complex(mu * (1 + 1j * eta)), float(soil.density))


def lining_medium(tunnel) -> Medium:
    """:class:`Medium` of the lining material of a :class:`~metrovib.ground.ground_params.TunnelParams`."""
    return Medium.from_moduli(tunnel.E, tunnel.poisson, tunnel.density, tunnel.loss_factor)
