"""Insertion loss of one track form re another: one-third-octave levels of the force into the
ground/invert (``ground_force``) of two results, their difference, and its figure.

``IL(f) = L_ref(f) - L(f)`` [dB] with ``L = 20 lg(F_rms / 1 N)`` of ``ground_force`` in each
one-third-octave band, the record continued evenly (no leakage of the train's weight arriving or
leaving, :func:`metrovib.assess.even_extension`); positive = less force reaches the structure.
Both results must have the same output time step.
"""

from __future__ import annotations

import numpy as np

from ..assess.bands import third_octave_levels

__all__ = ["force_levels", "insertion_loss", "fig_insertion_loss"]


def force_levels(time, force, fmin=4.0, fmax=200.0):
    """Nominal band centres [Hz] and levels [dB re 1 N] of the dynamic part of ``force`` [N].

    Parameters
    ----------
    time : array_like, shape (n,)
        Output times [s], uniformly spaced.
    force : array_like, shape (n,)
        Force [N].
    fmin, fmax : float
        Lowest and highest band centres [Hz].
    """
    t = np.asarray(time, dtype=float)
    g = np.asarray(force, dtype=float)
    fs = 1.0 / float(t[1] - t[0])
    fmax = min(fmax, fs / 2 / 1.13)
    out = third_octave_levels(g - g.mean(), fs, fmin=fmin, fmax=fmax, ref=1.0, extension="even")
    return out.centres_nominal, out.level_db


def insertion_loss(time, force, ref_time, ref_force, fmin=4.0, fmax=200.0):
    """``(centres [Hz], IL [dB], L [dB re 1 N], L_ref [dB re 1 N])`` of ``force`` re ``ref_force``.

    Parameters
    ----------
    time, force : array_like, shape (n,)
        The track form's output times [s] and ground force [N].
    ref_time, ref_force : array_like, shape (m,)
        The reference's.
    fmin, fmax : float
        Lowest and highest band centres [Hz].
    """
    if not np.isclose(time[1] - time[0], ref_time[1] - ref_time[0], rtol=1e-9):
        raise ValueError("insertion loss: the two results have different output time steps")
    c, lev = force_levels(time, force, fmin, fmax)
    c_ref, lev_ref = force_levels(ref_time, ref_force, fmin, fmax)
    n = min(c.size, c_ref.size)
    return c[:n], lev_ref[:n] - lev[:n], lev[:n], lev_ref[:n]


def fig_insertion_loss(centres, il: dict, reference: str):
    """Bar-and-line figure of insertion losses ``il`` (name -> dB per band) re ``reference``.

    Parameters
    ----------
    centres : array_like
        Nominal band centres [Hz].
    il : dict of str -> array_like
        Insertion loss [dB] per band of each track form.
    reference : str
        Name of the reference form (for the axis label).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 4.0), layout="constrained")
    ax = fig.add_subplot()
    x = np.arange(len(centres))
    for name, v in il.items():
        if name == reference:
            continue
        ax.plot(x, v, marker="o", label=name)
    ax.axhline(0.0, color="0.4", lw=0.8)
    ax.set_xticks(x, [f"{c:g}" for c in centres], rotation=90)
    ax.set_xlabel("one-third-octave band [Hz]")
    ax.set_ylabel(f"insertion loss re {reference} [dB]")
    ax.set_title("force into the invert: insertion loss")
    ax.legend()
    return fig
