"""Generate the API reference pages (``docs/api/``) from the packages' ``__all__`` at build time.

Each module of :data:`GROUPS` gets a page: its docstring, a summary table of every name in its
``__all__`` and the full entry of each name whose home it is. A name's home is the module that
defines it when that module has a page, else the deepest listed module that exports it; every
other page links to the home, so nothing is described twice.
"""

from __future__ import annotations

import importlib
import inspect
from pathlib import Path

#: (section title, modules) of the reference, in reading order.
GROUPS = [
    ("The package", ["metrovib", "metrovib.simulate", "metrovib.ensemble", "metrovib.dt_study", "metrovib.errors"]),
    ("Case", ["metrovib.case", "metrovib.case.config", "metrovib.case.params", "metrovib.case.presets",
              "metrovib.case.registry", "metrovib.case.plugins", "metrovib.report.key_table"]),
    ("Track, vehicle and contact", ["metrovib.fem.elements", "metrovib.track", "metrovib.track.forms",
                                    "metrovib.track.mesh_checks", "metrovib.vehicle", "metrovib.vehicle.full_car",
                                    "metrovib.vehicle.contact"]),
    ("Excitation", ["metrovib.excitation.irregularity", "metrovib.excitation.roughness", "metrovib.excitation"]),
    ("Engine and model", ["metrovib.engine", "metrovib.model", "metrovib.model.static", "metrovib.model.observers"]),
    ("Results", ["metrovib.results"]),
    ("Assessment", ["metrovib.assess", "metrovib.assess.assessment", "metrovib.assess.metrics",
                    "metrovib.assess.receptance", "metrovib.assess.resonance"]),
    ("Ground vibration", ["metrovib.propagation", "metrovib.propagation.ground_keys", "metrovib.ground",
                          "metrovib.halfspace"]),
    ("Parameter studies", ["metrovib.sweep"]),
    ("Reports", ["metrovib.report.html", "metrovib.report.insertion_loss"]),
]
MODULES = [m for _, mods in GROUPS for m in mods]


def _public(mod) -> list[str]:
    names = getattr(mod, "__all__", None)
    if names is None:
        raise RuntimeError(f"{mod.__name__} has no __all__; the API reference lists __all__ only")
    return [n for n in names if not n.startswith("_")]


def homes() -> dict[tuple[int, str], str]:
    """(id(object), name) -> the module whose page describes it."""
    mods = {m: importlib.import_module(m) for m in MODULES}
    out: dict[tuple[int, str], str] = {}
    for name in MODULES:
        for attr in _public(mods[name]):
            obj = getattr(mods[name], attr)
            key = (id(obj), attr)
            if key in out:
                continue
            defined = getattr(obj, "__module__", None) if (inspect.isclass(obj) or callable(obj)) else None
            if defined in mods and attr in _public(mods[defined]):
                out[key] = defined
            else:
                exporters = [m for m in MODULES if attr in _public(mods[m]) and getattr(mods[m], attr) is obj]
                out[key] = max(exporters, key=lambda m: m.count("."))
    return out


def _directive(obj) -> str:
    if inspect.isclass(obj):
        return "autoexception" if issubclass(obj, BaseException) else "autoclass"
    if inspect.isfunction(obj) or inspect.isbuiltin(obj) or hasattr(obj, "py_func"):
        return "autofunction"
    return "autodata"


def _relative(home: str, current: str) -> str:
    """The prefix naming ``home`` from inside ``current`` (autosummary resolves it there)."""
    if home == current:
        return ""
    if home.startswith(current + "."):
        return home[len(current) + 1:] + "."
    return home + "."


def module_page(name: str, home: dict[tuple[int, str], str]) -> str:
    """reST of one module's page."""
    mod = importlib.import_module(name)
    lines = [f"``{name}``", "=" * (len(name) + 4), "", f".. automodule:: {name}", "   :no-members:", "",
             f".. currentmodule:: {name}", ""]
    names = _public(mod)
    if names:
        lines += [".. autosummary::", "   :nosignatures:", ""]
        lines += [f"   ~{_relative(home[(id(getattr(mod, n)), n)], name)}{n}" for n in names]
        lines += [""]
    for n in names:
        obj = getattr(mod, n)
        if home[(id(obj), n)] != name:
            continue
        d = _directive(obj)
        lines += [f".. {d}:: {n}"]
        if d == "autoclass":
            lines += ["   :members:", "   :show-inheritance:"]
        if d == "autodata":
            lines += ["   :no-value:"]
        lines += [""]
    return "\n".join(lines) + "\n"


def index_page() -> str:
    lines = ["API reference", "=============", "",
             "Every public name: the names each module lists in its ``__all__``. ``import metrovib`` gives "
             "the common entry points (:func:`metrovib.load_case`, :func:`metrovib.simulate`, "
             ":func:`metrovib.open_result`); the rest live in their modules. Units are SI throughout.", ""]
    for title, mods in GROUPS:
        lines += [title, "-" * len(title), "", ".. toctree::", "   :maxdepth: 1", ""]
        lines += [f"   {m}" for m in mods] + [""]
    return "\n".join(lines)


def _write(path: Path, text: str) -> None:
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def generate(app) -> None:
    out = Path(app.srcdir) / "api"
    out.mkdir(exist_ok=True)
    home = homes()
    _write(out / "index.rst", index_page())
    for name in MODULES:
        _write(out / f"{name}.rst", module_page(name, home))
    stale = {p.stem for p in out.glob("*.rst")} - set(MODULES) - {"index"}
    for s in stale:
        (out / f"{s}.rst").unlink()


def _no_borrowed_docstring(app, what, name, obj, options, lines):
    """A constant without a ``#:`` comment would show its type's docstring: say what type it is instead."""
    if what not in ("data", "attribute"):
        return
    kind = type(obj)
    doc = kind.__dict__.get("__doc__")
    if lines and isinstance(doc, str) and doc.strip() and lines[0].strip() == inspect.cleandoc(doc).splitlines()[0]:
        lines[:] = [] if kind.__module__ == "builtins" else [f"A :class:`~{kind.__module__}.{kind.__qualname__}`."]


def setup(app):
    app.connect("builder-inited", generate)
    app.connect("autodoc-process-docstring", _no_borrowed_docstring, priority=400)  # before numpydoc
    return {"parallel_read_safe": True, "parallel_write_safe": True}
