"""The table of a case's own criteria at its receivers (``metrovib run``, ``metrovib propagate``)."""

from __future__ import annotations

import numpy as np
from rich.markup import escape
from rich.table import Table

__all__ = ["verdict_table"]


def verdict_table(criteria, levels, receivers, buildings, bands) -> Table | None:
    """A rich table of :func:`metrovib.assess.criteria.evaluate` for ``criteria`` (None without any).

    Parameters
    ----------
    criteria : sequence of CriterionParams
        The case's ``[[criteria]]``.
    levels : mapping
        Receiver quantities by name (a Result's series or a result Dataset).
    receivers, buildings : sequence of str
        Receiver names and building types ('' for none).
    bands : array_like
        Band centres [Hz] of the per-band quantities.
    """
    from ..assess.criteria import QUANTITIES, evaluate

    if not criteria:
        return None
    tab = Table(title="the case's criteria at the receivers", header_style="bold")
    for col in ("criterion", "receiver", "quantity", "level", "limit", "margin", "verdict", "source"):
        tab.add_column(col, justify="right" if col in ("level", "limit", "margin") else "left")
    for v in evaluate(criteria, levels, list(receivers), list(buildings), np.asarray(bands, dtype=float)):
        unit = QUANTITIES[v.quantity][0]
        what = v.quantity + (f" ({v.band:g} Hz band)" if v.band is not None else "")
        tab.add_row(escape(v.criterion + (f" [{v.period}]" if v.period else "")), escape(v.receiver), what,
                    f"{v.level:.1f} {unit}", f"{v.limit:.1f}", f"{v.margin:+.1f} dB", "meets" if v.meets else "EXCEEDS",
                    escape(v.source))
    return tab
