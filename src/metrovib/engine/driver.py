"""The compiled engine's driver: factor once, then call the compiled loops in chunks of steps.

:func:`prepare` turns a :class:`~metrovib.engine.records.KernelInput` into the compiled-side
records (band storage of M and C, the banded Cholesky factor of the effective matrix, the
vehicle's effective inverse and wheel compliance). :func:`run_compiled` advances one realisation,
:func:`run_compiled_ensemble` many realisations of one case at once. Neither sees a case.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .banded import BandedCholesky, half_bandwidth, history_rows
from .ensemble_kernel import ensemble_loop
from .failure import EngineFailure, check_growth, growth_bounds, mid_deflection, total_load
from .kernel import STATUS_NOT_POSITIVE_DEFINITE, time_loop, use_second_solve
from .newmark import NewmarkCoefficients, effective_matrix
from .records import Band, KernelInput, Series, State, VehicleStep, validate

__all__ = ["Prepared", "prepare", "run_compiled", "run_compiled_ensemble", "output_block", "EngineFailure",
           "CHUNK"]

#: steps per compiled call (progress granularity)
CHUNK = 4096


@dataclass
class Prepared:
    """The compiled-side records of one :class:`KernelInput` (shared by ensemble members)."""

    band: Band
    vehicle: VehicleStep
    co: np.ndarray
    resolve: bool
    kd: int
    n_dof: int
    n_vdof: int
    n_wheels: int

    def counters_dict(self, counters, pext_max, pext_min, n_steps) -> dict:
        return {"contact_iterations": int(counters[0]), "contact_iterations_max": int(counters[1]),
                "liftoff_wheel_steps": int(counters[2]), "column_solves": int(counters[3]),
                "contact_force_max": float(pext_max), "contact_force_min": float(pext_min),
                "n_steps": int(n_steps), "engine": "compiled", "half_bandwidth": int(self.kd)}


def prepare(k: KernelInput) -> Prepared:
    """Factor the effective matrices of ``k`` and lay out the compiled-side records.

    Raises
    ------
    EngineFailure
        With ``not_positive_definite`` when an effective matrix cannot be factored.
    """
    validate(k)
    tr, veh = k.track, k.vehicle
    co = NewmarkCoefficients(k.beta, k.gamma, k.wheels.dt)
    kd = half_bandwidth(tr.M, tr.C, tr.K)
    nv = veh.M.shape[0]
    nw = k.wheels.x0.size
    try:
        chol = BandedCholesky(effective_matrix(tr.M, tr.C, tr.K, co), kd)
        kvinv = np.linalg.inv(effective_matrix(veh.M, veh.C, veh.K, co)) if nv else np.zeros((0, 0))
    except np.linalg.LinAlgError:
        raise EngineFailure(STATUS_NOT_POSITIVE_DEFINITE, 0) from None
    wd = np.where(veh.wheel_dofs >= 0, veh.wheel_dofs, 0).astype(np.int64)
    hv = kvinv[:, wd] if nv else np.zeros((0, nw))
    cvw = hv[wd, :] if nv else np.zeros((nw, nw))
    band = Band(*history_rows(tr.M, tr.C, kd), *chol.arrays)
    vstep = VehicleStep(np.ascontiguousarray(veh.M, dtype=float), np.ascontiguousarray(veh.C, dtype=float),
                        kvinv, np.ascontiguousarray(hv), np.ascontiguousarray(cvw),
                        np.ascontiguousarray(veh.gravity_force, dtype=float), wd)
    return Prepared(band, vstep, co.values, use_second_solve(nw, kd), kd, tr.M.shape[0], nv, nw)


def _chunks(n_steps, progress):
    done = 0
    while done < n_steps:
        stop = min(done + CHUNK, n_steps)
        yield done, stop
        done = stop
        if progress is not None:
            progress(done, n_steps)


def run_compiled(k: KernelInput, out: Series, progress=None, prepared: Prepared | None = None) -> dict:
    """Advance one realisation with :func:`metrovib.engine.kernel.time_loop`, writing into ``out``.

    Raises
    ------
    EngineFailure
        On a non-finite state, a fixed-point contact iteration that does not converge, or a state
        grown beyond :func:`~metrovib.engine.failure.growth_bounds` (checked after every chunk).
    """
    ks = prepared or prepare(k)
    st, nw = k.initial, ks.n_wheels
    state = State(st.track.copy(), np.zeros(ks.n_dof), np.zeros(ks.n_dof), st.vehicle.copy(),
                  np.zeros(ks.n_vdof), np.zeros(ks.n_vdof), st.contact_force.astype(float).copy(),
                  np.zeros((nw, 4, ks.n_dof)), -np.ones(nw, dtype=np.int64))
    counters = np.zeros(4, dtype=np.int64)
    pext = np.concatenate([np.full(nw, -np.inf), np.full(nw, np.inf)])
    om = k.output
    bounds = growth_bounds(k)
    for s0, s1 in _chunks(k.n_steps, progress):
        status, at = time_loop(ks.band, k.layer, ks.vehicle, k.wheels, k.solver, om, ks.co, ks.resolve, state,
                               out, counters, pext, s0, s1)
        if status:
            raise EngineFailure(status, at)
        check_growth(state.u, state.uv, bounds, s1)
    pmax = np.max(pext[:nw]) if k.n_steps else np.max(st.contact_force)
    pmin = np.min(pext[nw:]) if k.n_steps else np.min(st.contact_force)
    return ks.counters_dict(counters, pmax, pmin, k.n_steps)


def output_block(outs) -> list[Series]:
    """``outs`` (one :class:`Series` per realisation, row 0 set) as rows of one ``[R, ...]`` block.

    The block is allocated with zeros (pages are touched only where written) and gets row 0 of
    every realisation; the returned Series are views ``block[r]``, which
    :func:`run_compiled_ensemble` fills in place (no stacking, no copy back).

    Parameters
    ----------
    outs : list of Series
        One per realisation, all of the same shapes (outputs in SI units, row 0 the static state).
    """
    R = len(outs)
    blocks = []
    for i in range(len(Series._fields)):
        b = np.zeros((R,) + outs[0][i].shape)
        for r, o in enumerate(outs):
            b[r, :1] = o[i][:1]
        blocks.append(b)
    return [Series(*(b[r] for b in blocks)) for r in range(R)]


def _block_of(outs):
    """The ``[R, ...]`` block whose rows ``outs`` are (:func:`output_block`), or None."""
    blocks = []
    for i in range(len(Series._fields)):
        b = outs[0][i].base
        if not (isinstance(b, np.ndarray) and b.flags.c_contiguous and b.shape == (len(outs),) + outs[0][i].shape
                and all(o[i].base is b and o[i].ctypes.data == b[r].ctypes.data for r, o in enumerate(outs))):
            return None
        blocks.append(b)
    return Series(*blocks)


def run_compiled_ensemble(inputs, outs, progress=None) -> list[dict]:
    """Advance realisations ``inputs`` (same case but the irregularity) together.

    ``inputs[0]`` provides the shared matrices; every input brings its own irregularity
    ``wheels.r`` and initial state. ``outs`` are the realisations' :class:`Series`; when they
    are the rows of one block (:func:`output_block`) the loop writes into it directly, otherwise
    they are stacked into one and copied back. Returns one counters dict per realisation.

    Raises
    ------
    EngineFailure
        With the failing realisation's index (the growth test as in :func:`run_compiled`).
    """
    base = inputs[0]
    ks = prepare(base)
    R, nw = len(inputs), ks.n_wheels
    u = np.ascontiguousarray(np.column_stack([m.initial.track for m in inputs]))
    uv = np.ascontiguousarray(np.stack([m.initial.vehicle for m in inputs]).reshape(R, ks.n_vdof))
    p = np.ascontiguousarray(np.stack([m.initial.contact_force for m in inputs]).astype(float))
    state = State(u, np.zeros_like(u), np.zeros_like(u), uv, np.zeros_like(uv), np.zeros_like(uv), p,
                  np.zeros((nw, 4, ks.n_dof)), -np.ones(nw, dtype=np.int64))
    wheels = base.wheels._replace(r=np.ascontiguousarray(np.stack([m.wheels.r for m in inputs])))
    counters = np.zeros((R, 4), dtype=np.int64)
    pext = np.concatenate([np.full((R, nw), -np.inf), np.full((R, nw), np.inf)], axis=1)
    arrays = _block_of(outs)
    copy_back = arrays is None
    if copy_back:
        arrays = Series(*(np.ascontiguousarray(np.stack([o[i] for o in outs])) for i in range(len(Series._fields))))
    om = base.output
    mid = mid_deflection(base, total_load(base))
    bounds = [growth_bounds(m, mid) for m in inputs]
    for s0, s1 in _chunks(base.n_steps, progress):
        status, at, r = ensemble_loop(ks.band, base.layer, ks.vehicle, wheels, base.solver, om, ks.co, ks.resolve,
                                      state, arrays, counters, pext, s0, s1)
        if status:
            raise EngineFailure(status, at, r)
        for i in range(R):
            check_growth(state.u[:, i], state.uv[i], bounds[i], s1, i)
    if copy_back:
        for i, o in enumerate(outs):
            for dst, src in zip(o, arrays):
                dst[:] = src[i]
    counters[:, 3] = counters[0, 3]
    return [ks.counters_dict(counters[i], np.max(pext[i, :nw]), np.min(pext[i, nw:]), base.n_steps)
            for i in range(R)]
