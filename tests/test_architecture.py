"""Meta-tests of the package's conventions (in the spirit of python-control's kwargs_test.py).

- the import graph of ``metrovib`` has no cycle (module-level and function-level imports alike);
- the engines import no configuration, schema, registry, pydantic or matplotlib (directly or
  through other metrovib modules);
- matplotlib is imported only under ``metrovib.report``;
- every registered schema (and every schema nested in it) is frozen and forbids unknown keys;
- the registries enforce their contract (a built-in is replaced only on request);
- the public API has numpydoc docstrings with a Parameters section that gives units.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import pathlib
import typing

import pytest
from pydantic import BaseModel

import metrovib
from metrovib.case.params import Params
from metrovib.case.registry import REGISTRIES, TRACKS, RegistryError

SRC = pathlib.Path(metrovib.__file__).resolve().parent
FORBIDDEN_IN_ENGINE = ("pydantic", "matplotlib", "metrovib.case", "typer", "xarray")


def _modules():
    out = {}
    for f in SRC.rglob("*.py"):
        parts = ("metrovib",) + f.relative_to(SRC).with_suffix("").parts
        name = ".".join(parts[:-1]) if parts[-1] == "__init__" else ".".join(parts)
        out[name] = f
    return out


MODULES = _modules()


def _imports(name: str, path: pathlib.Path) -> set[str]:
    """Every module ``name`` imports (absolute names), at any depth of its code."""
    pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                base = ".".join(parent + ([base] if base else []))
            found.add(base)
            found.update(f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in MODULES)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return found


GRAPH = {m: {t for t in _imports(m, f) if t in MODULES and t != m and not m.startswith(t + ".")}
         for m, f in MODULES.items()}
EXTERNAL = {m: {t for t in _imports(m, f) if not t.startswith("metrovib")} for m, f in MODULES.items()}


def _closure(module: str) -> set[str]:
    seen, todo = set(), [module]
    while todo:
        for t in GRAPH[todo.pop()]:
            if t not in seen:
                seen.add(t)
                todo.append(t)
    return seen


def test_the_import_graph_has_no_cycle():
    cycles, state = [], {}

    def visit(m, stack):
        state[m] = 1
        stack.append(m)
        for t in sorted(GRAPH[m]):
            if state.get(t) == 1:
                cycles.append(" -> ".join(stack[stack.index(t):] + [t]))
            elif t not in state:
                visit(t, stack)
        stack.pop()
        state[m] = 2

    for m in sorted(GRAPH):
        if m not in state:
            visit(m, [])
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_the_graph_walker_sees_lazy_imports():
    """The walker must see imports inside functions, or the cycle test could not fail."""
    assert "metrovib.report.plots" in GRAPH["metrovib.results.result"]   # Result.plot imports lazily


#: the stages of the chain, in order: a module may import its own stage and earlier ones only
STAGES = (
    ("foundation", ("metrovib.errors", "metrovib._version", "metrovib.fem")),
    ("case", ("metrovib.case",)),
    ("track, vehicle, excitation", ("metrovib.track", "metrovib.vehicle", "metrovib.excitation")),
    ("engine", ("metrovib.engine",)),
    ("model", ("metrovib.model",)),
    ("results", ("metrovib.results",)),
    ("assess", ("metrovib.assess",)),
    ("propagation", ("metrovib.propagation", "metrovib.ground", "metrovib.halfspace")),
    ("drivers", ("metrovib.simulate", "metrovib.ensemble", "metrovib.dt_study")),
    ("sweep", ("metrovib.sweep",)),
    ("report", ("metrovib.report",)),
    ("cli", ("metrovib.cli",)),
    ("public API", ("metrovib", "metrovib._compat")),
)
#: imports against the stage order, each inside one function and for one stated reason
UPWARD_ALLOWED = {
    ("metrovib.results.result", "metrovib.report.plots"): "Result.plot(), a convenience method for the figures",
}


def _stage(module: str) -> int:
    best = None
    for i, (_, prefixes) in enumerate(STAGES):
        for p in prefixes:
            if module == p or module.startswith(p + "."):
                if best is None or len(p) > best[1]:
                    best = (i, len(p))
    assert best is not None, f"{module} belongs to no stage: add it to STAGES"
    return best[0]


def test_every_module_belongs_to_a_stage():
    for m in MODULES:
        _stage(m)


def test_no_module_imports_a_later_stage():
    bad = []
    for m, targets in GRAPH.items():
        for t in targets:
            if _stage(t) > _stage(m) and (m, t) not in UPWARD_ALLOWED:
                bad.append(f"{m} ({STAGES[_stage(m)][0]}) imports {t} ({STAGES[_stage(t)][0]})")
    assert not bad, "imports against the stage order:\n" + "\n".join(sorted(bad))


def test_the_allowed_upward_imports_are_lazy_and_still_needed():
    for (m, t), why in UPWARD_ALLOWED.items():
        assert t in GRAPH[m], f"{m} no longer imports {t}: drop it from UPWARD_ALLOWED"
        tree = ast.parse(MODULES[m].read_text())
        top = {a for node in tree.body if isinstance(node, ast.ImportFrom) for a in [node.module or ""]}
        assert not any(t.endswith(x) for x in top if x), f"{m} imports {t} at module level ({why})"


def test_the_top_level_keeps_the_public_api_only():
    top = sorted(f.name for f in SRC.glob("*.py"))
    assert top == ["__init__.py", "_compat.py", "_version.py", "dt_study.py", "ensemble.py", "errors.py",
                   "simulate.py"], top


def test_no_two_modules_share_a_name():
    names = {}
    for m in MODULES:
        leaf = m.rpartition(".")[2]
        names.setdefault(leaf, []).append(m)
    clash = {k: v for k, v in names.items() if len(v) > 1}
    assert not clash, clash


def test_no_module_is_over_400_lines():
    long = {m: n for m, f in MODULES.items() if (n := len(f.read_text().splitlines())) > 400}
    assert not long, long


@pytest.mark.parametrize("module", sorted(m for m in MODULES if m.startswith("metrovib.engine")))
def test_engine_modules_import_no_configuration_schema_registry_or_plotting(module):
    reach = _closure(module) | {module}
    bad = {t for t in reach if t.startswith(FORBIDDEN_IN_ENGINE)}
    bad |= {f"{m} imports {e}" for m in reach for e in EXTERNAL[m] if e.split(".")[0] in ("pydantic", "matplotlib",
                                                                                         "typer", "xarray")}
    assert not bad, f"{module} reaches {sorted(bad)}"
    assert all(not t.startswith("metrovib.") or t.startswith(("metrovib.engine", "metrovib.fem", "metrovib.errors"))
               for t in reach), f"{module} reaches physics or I/O modules: {sorted(reach)}"


def test_matplotlib_is_imported_only_under_report():
    users = sorted(m for m, ext in EXTERNAL.items() if any(e.split(".")[0] == "matplotlib" for e in ext))
    assert users and all(m.startswith("metrovib.report") for m in users), users


def test_importing_metrovib_does_not_import_matplotlib_or_switch_backends():
    import subprocess
    import sys

    code = ("import sys, metrovib, metrovib.cli, metrovib.sweep, metrovib.assess; "
            "print('matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_figures_leave_matplotlib_global_state_alone(tmp_path):
    import matplotlib

    metrovib.simulate  # noqa: B018
    before = dict(matplotlib.rcParams)
    backend = matplotlib.get_backend()
    case = metrovib.load_case(pathlib.Path(__file__).parents[1] / "examples" / "paper_40ms.toml")
    res = metrovib.simulate(case.updated({"run.x_end": 6.0}))
    figs = res.plot()
    assert figs and all(type(f).__name__ == "Figure" for f in figs.values())
    from metrovib.report.html import report_html

    res.save(tmp_path / "r.nc")
    report_html(metrovib.open_result(tmp_path / "r.nc"))
    assert dict(matplotlib.rcParams) == before and matplotlib.get_backend() == backend


# ---------------------------------------------------------------- schemas
def _nested_models(model: type) -> set[type]:
    out = {model}
    for fld in model.model_fields.values():
        for arg in _flatten(fld.annotation):
            if isinstance(arg, type) and issubclass(arg, BaseModel) and arg not in out:
                out |= _nested_models(arg)
    return out


def _flatten(annotation):
    yield annotation
    for arg in typing.get_args(annotation):
        yield from _flatten(arg)


SCHEMAS = sorted({s for reg in REGISTRIES.values() for n in reg.names() for s in _nested_models(reg.get(n).params)}
                 | _nested_models(metrovib.case.params.RunParams) | _nested_models(metrovib.case.params.OutputParams),
                 key=lambda s: s.__qualname__)


@pytest.mark.parametrize("schema", SCHEMAS, ids=lambda s: s.__qualname__)
def test_every_schema_is_frozen_and_closed(schema):
    cfg = schema.model_config
    assert cfg.get("frozen") is True and cfg.get("extra") == "forbid", schema
    for name, fld in schema.model_fields.items():
        if name != "model":                      # the registry tag: its value is its meaning
            assert fld.description, f"{schema.__qualname__}.{name} has no description (units go there)"


# ---------------------------------------------------------------- registries
class _Good(Params):
    model: typing.Literal["arch_test_beam"] = "arch_test_beam"


def test_register_refuses_to_replace_a_built_in_without_the_flag():
    entry = TRACKS.get("slab3")
    with pytest.raises(RegistryError, match="built-in"):
        TRACKS.register("slab3", entry.params, entry.build)
    with pytest.raises(RegistryError, match="cannot be removed"):
        TRACKS.unregister("slab3")


def test_register_checks_schema_and_builder():
    class Open(BaseModel):
        model: typing.Literal["arch_open"] = "arch_open"

    with pytest.raises(RegistryError, match="frozen"):
        TRACKS.register("arch_open", Open, lambda p: None)
    with pytest.raises(RegistryError, match="model: Literal"):
        TRACKS.register("other_name", _Good, lambda p: None)
    with pytest.raises(RegistryError, match="positional"):
        TRACKS.register("arch_test_beam", _Good, lambda: None)
    with pytest.raises(RegistryError, match="letters"):
        TRACKS.register("bad name", _Good, lambda p: None)


def test_build_checks_what_the_builder_returns():
    TRACKS.register("arch_test_beam", _Good, lambda p: "not a track")
    try:
        with pytest.raises(RegistryError, match="TrackSystem"):
            TRACKS.build(_Good())
        TRACKS.register("arch_test_beam", _Good, lambda p: None, replace=True)   # a user model: flag needed
    finally:
        TRACKS.unregister("arch_test_beam")
    assert "arch_test_beam" not in TRACKS


# ---------------------------------------------------------------- docstrings of the public API
def _public_functions():
    mods = ["metrovib", "metrovib.assess", "metrovib.assess.receptance", "metrovib.excitation.irregularity", "metrovib.model.static",
            "metrovib.fem.elements", "metrovib.ground", "metrovib.halfspace", "metrovib.excitation", "metrovib.propagation",
            "metrovib.track", "metrovib.engine.newmark", "metrovib.assess.noise", "metrovib.assess.criteria",
            "metrovib.ground.fta_general", "metrovib.propagation.receiver_noise"]
    seen = {}
    for name in mods:
        mod = importlib.import_module(name)
        for attr in getattr(mod, "__all__", []):
            obj = getattr(mod, attr)
            if inspect.isfunction(obj) and obj.__module__.startswith("metrovib"):
                seen[f"{obj.__module__}.{obj.__name__}"] = obj
    return sorted(seen.items())


UNIT = ("[", "Hz", " m", "N", "dB", "s]", "kg", "Pa", "rad", "unit", "-")


@pytest.mark.parametrize("name,func", _public_functions(), ids=lambda v: v if isinstance(v, str) else "")
def test_public_functions_document_parameters_with_units(name, func):
    params = [p for p in inspect.signature(func).parameters.values() if p.name not in ("self", "cls")
              and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]
    doc = inspect.getdoc(func) or ""
    assert doc, f"{name} has no docstring"
    if not params:
        return
    assert "Parameters\n----------" in doc, f"{name}: no numpydoc Parameters section"
    section = doc.split("Parameters\n----------", 1)[1].split("\n\n")[0]
    for p in params:
        assert p.name in section, f"{name}: parameter {p.name!r} is not documented"
    assert any(u in section for u in UNIT), f"{name}: the Parameters section gives no units"


def test_the_architecture_page_lists_every_module():
    """docs/architecture.md carries the module tree (one line per module) of the package as it is."""
    page = (pathlib.Path(__file__).resolve().parents[1] / "docs" / "architecture.md").read_text(encoding="utf-8")
    tree = page.split("src/metrovib/\n", 1)[1].split("```", 1)[0]
    listed, stack = set(), []
    for line in tree.splitlines():
        if not line.strip():
            continue
        depth = (len(line) - len(line.lstrip())) // 2 - 1
        name = line.split()[0]
        stack = stack[:depth]
        if name.endswith("/"):
            stack.append(name[:-1])
            listed.add(".".join(["metrovib", *stack]))
        elif name == "__init__.py":
            listed.add("metrovib")
        else:
            listed.add(".".join(["metrovib", *stack, name[:-3]]))
    assert listed == set(MODULES), (sorted(set(MODULES) - listed), sorted(listed - set(MODULES)))
