"""Finite-element building blocks shared by the track and the engines.

:mod:`~metrovib.fem.elements`
    Euler–Bernoulli and Timoshenko beam elements: shape functions and element matrices.
:mod:`~metrovib.fem.contact_layer`
    :class:`~metrovib.fem.contact_layer.ContactLayer`, the layer the wheels run on.

Pure numerics (numpy only): imported by :mod:`metrovib.track` and :mod:`metrovib.engine`, it
imports nothing of metrovib but :mod:`metrovib.errors`.
"""

from .contact_layer import ContactLayer
from .elements import *  # noqa: F401,F403
from .elements import __all__ as _elements

__all__ = ["ContactLayer", *_elements]
