"""Ensembles: many irregularity realisations of one case, advanced together.

All realisations share the track, vehicle, factorisation, wheel positions and contact
compliance; only the irregularity (and so the contact forces and states) differ. Each member's
result is identical, to rounding, to its single run with the same seed (bit for bit when the
block is run by the single-run kernel, fewer than :data:`MIN_MULTI` seeds).

:func:`ensemble_receivers` adds the receivers of a case with ``[tunnel]``, ``[soil]`` and
``[[receivers]]`` to every member: the transfer functions (and the substructure correction) do
not depend on the train or the irregularity, so they are computed once and reused for every
seed; each member then equals its single run with receivers.
"""

from __future__ import annotations

import time as _time

from .case.config import Case
from .engine import EngineFailure, run_compiled, run_compiled_ensemble
from .engine.driver import output_block
from .errors import CaseError
from .model.builder import build_model
from .results.result import Result
from .simulate import engine_error, initial_outputs, make_result

__all__ = ["simulate_ensemble", "ensemble_receivers", "parse_seeds", "BLOCK"]

#: realisations per compiled pass
BLOCK = 64
#: below this many realisations in a block the single-run kernel is faster (measured)
MIN_MULTI = 12


def parse_seeds(text: str) -> list[int]:
    """``"1-64"``, ``"1..64"``, ``"3,5,9"`` or combinations (``"1-4,10"``) -> list of seeds.

    Raises
    ------
    ValueError
        Saying which part is not a seed or a range.
    """
    seeds: list[int] = []
    for part in str(text).replace(" ", "").split(","):
        if not part:
            continue
        sep = ".." if ".." in part else ("-" if "-" in part[1:] else None)
        try:
            if sep:
                lo, hi = (int(x) for x in part.split(sep, 1))
                if hi < lo:
                    raise ValueError
                seeds.extend(range(lo, hi + 1))
            else:
                seeds.append(int(part))
        except ValueError:
            raise ValueError(f"seeds: {part!r} is not a seed or an inclusive range; allowed: "
                            f"'1-64', '1..64', '3,5,9'") from None
    if not seeds or min(seeds) < 0:
        raise ValueError("seeds: give one or more non-negative integer seeds")
    return seeds


def simulate_ensemble(case: Case, seeds, *, block: int = BLOCK, progress=None) -> list[Result]:
    """Run ``case`` once per irregularity seed, all seeds advanced together.

    Parameters
    ----------
    case : Case
        A case whose irregularity has a ``seed`` (e.g. ``model = "fra"``) and whose
        ``run.engine`` is ``"compiled"``; all values in SI units.
    seeds : iterable of int
        Irregularity seeds; results come back in this order.
    block : int
        Realisations per compiled pass [-].
    progress : callable, optional
        ``progress(realisations_done, n_realisations)`` after each block (counts [-]).

    Returns
    -------
    list of Result
        One result per seed; ``counters["wall_time_s"]`` is the ensemble's wall time per member.
    """
    seeds = [int(s) for s in seeds]
    if "seed" not in type(case.irregularity).model_fields:
        raise CaseError(f"irregularity.model: {case.irregularity.model!r} has no seed; an ensemble "
                        f"needs a random irregularity (e.g. 'fra')", key="irregularity.model")
    if case.run.engine != "compiled":
        raise CaseError("run.engine: ensembles run on the compiled engine only; allowed: 'compiled'",
                        key="run.engine")
    t0 = _time.perf_counter()
    base = None
    results: list[Result] = []
    for start in range(0, len(seeds), block):
        cases = [case.updated({"irregularity.seed": s}) for s in seeds[start:start + block]]
        if base is None:
            base = build_model(cases[0])
        models = [build_model(c, base=base) for c in cases]
        outs = [initial_outputs(m) for m in models]
        try:
            if len(models) >= MIN_MULTI:
                outs = output_block(outs)
                counters = run_compiled_ensemble([m.kernel for m in models], outs)
            else:
                counters = []
                for m, o in zip(models, outs):
                    try:
                        counters.append(run_compiled(m.kernel, o))
                    except EngineFailure as exc:
                        exc.realisation = len(counters)
                        raise
        except EngineFailure as exc:
            raise engine_error(models[exc.realisation], exc) from None
        results.extend(make_result(m, o, c) for m, o, c in zip(models, outs, counters))
        if progress is not None:
            progress(len(results), len(seeds))
    wall = (_time.perf_counter() - t0) / max(1, len(seeds))
    for r in results:
        r.counters["wall_time_s"] = wall
        r.counters["ensemble_size"] = len(seeds)
    return results


def ensemble_receivers(case: Case, results, *, workers=1, cache_dir=None, progress=None) -> list[Result]:
    """The members of an ensemble with their receivers (:func:`metrovib.propagation.with_receivers`).

    Parameters
    ----------
    case : Case
        The ensemble's case; its ``ground`` (tunnel, soil, receivers) is used for every member.
    results : list of Result
        Members from :func:`simulate_ensemble` (each holding ``blocked_invert_force_per_metre`` [N/m]).
    workers : int or distributed.Client
        Processes over frequencies for the transfer functions (computed for the first member).
    cache_dir : str or Path, optional
        Disk cache of the transfer functions; with or without it the tables are kept in memory
        for the whole ensemble (:func:`metrovib.ground.cache.in_memory`).
    progress : callable, optional
        ``progress(members_done, n_members)`` after each member (counts [-]).

    Returns
    -------
    list of Result
        The members with the receiver variables, in the order of ``results`` (``results`` itself
        when the case has no ground sections).
    """
    if case.ground is None:
        return list(results)
    from .ground import cache as gcache
    from .propagation.chain import with_receivers
    from .track.forms import build_track

    track = build_track(case.track)
    out: list[Result] = []
    with gcache.in_memory():
        for res in results:
            out.append(with_receivers(res, case.ground, track, workers=workers, cache_dir=cache_dir))
            if progress is not None:
                progress(len(out), len(results))
    return out
