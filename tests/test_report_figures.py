"""The report's contact-force figure stays readable for a whole train."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from metrovib.report.figures import MAX_WHEEL_LINES, fig_contact_force
from metrovib.report.style import styled


def _inputs(n_wheels, peak_wheel):
    t = np.linspace(0.0, 2.0, 4001)
    p = 70e3 + 5e3 * np.sin(2 * np.pi * 3.0 * t[:, None] + np.arange(n_wheels))
    p[2000, peak_wheel] = 120e3
    ds = {"time": SimpleNamespace(values=t), "contact_force": SimpleNamespace(values=p),
          "wheel_position": SimpleNamespace(values=np.tile(10.0 + 20.0 * t[:, None], (1, n_wheels)))}
    a = SimpleNamespace(counters={"static_contact_force": 70e3},
                        case=SimpleNamespace(run=SimpleNamespace(speed=20.0), track=SimpleNamespace(sections=[])))
    return a, ds, p


@pytest.mark.parametrize("n_wheels, peak_wheel", [(2, 1), (24, 7)])
def test_a_train_is_drawn_as_an_envelope_and_a_few_named_wheels(n_wheels, peak_wheel):
    a, ds, p = _inputs(n_wheels, peak_wheel)
    with styled() as plt:
        fig = fig_contact_force(plt, a, ds)
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    wheel_lines = [line for line in ax.lines if line.get_label().startswith("wheel")]
    if n_wheels <= MAX_WHEEL_LINES:
        assert len(wheel_lines) == n_wheels
    else:
        assert [line.get_label() for line in wheel_lines] == ["wheel 0 (leading)", "wheel 23 (last)",
                                                               "wheel 7 (highest peak)"]
        band = ax.collections[0].get_paths()[0].vertices[:, 1]
        assert band.max() == pytest.approx(1e-3 * p.max()) and band.min() == pytest.approx(1e-3 * p.min())
        assert len(labels) <= 6
    assert max(line.get_ydata().max() for line in wheel_lines) == pytest.approx(120.0)
