"""Output under faults: an unusable path, a full disk, two writers, Ctrl-C; the result format version.

Every failure gives one message naming the path and the reason (exit 2 for a path that cannot be
used, 1 for an I/O failure, 130 for SIGINT) and leaves no partial or temporary file.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import resource
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

import metrovib
from metrovib.cli.main import app
from metrovib.errors import OutputError, ResultFormatError
from metrovib.results.result_format import RESULT_FORMAT_VERSION
from metrovib.results.safe_output import atomic_write, check_output_folder

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="module")
def short_case(tmp_path_factory):
    """A 0.5 m run of the paper case (a few hundred steps), as a case file, and its result."""
    folder = tmp_path_factory.mktemp("case")
    case = metrovib.load_case(EXAMPLES / "paper_40ms.toml").updated({"run.x_end": 5.5})
    path = folder / "short.toml"
    path.write_text(case.to_toml())
    return path, metrovib.simulate(case)


def flat(text: str) -> str:
    """``text`` without whitespace (rich wraps long paths anywhere)."""
    return "".join(text.split())


def files_in(folder) -> list:
    return sorted(p.name for p in Path(folder).rglob("*"))


@contextlib.contextmanager
def mounted_tmpfs(where: Path, options: str):
    """A tmpfs at ``where`` (root only; skips the test where it cannot be mounted)."""
    where.mkdir()
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(where)], capture_output=True)
    if res.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {res.stderr.decode().strip()}")
    try:
        yield where
    finally:
        subprocess.run(["umount", "--lazy", str(where)], check=True)   # the NetCDF library may keep a handle


@pytest.fixture()
def readonly_folder(tmp_path):
    """A folder this process cannot write to: mode 0555, or (as root, who may write anyway) a
    read-only tmpfs."""
    if os.geteuid() != 0:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        yield ro
        ro.chmod(0o755)
    else:
        with mounted_tmpfs(tmp_path / "ro", "ro,size=16k") as ro:
            yield ro


# ---------------------------------------------------------------- a path that cannot be used
def test_a_read_only_folder_gives_one_error_naming_path_and_reason(readonly_folder):
    target = readonly_folder / "sub" / "out.nc"
    with pytest.raises(OutputError) as info:
        atomic_write(target, lambda tmp: Path(tmp).write_text("x"))
    reason = "Read-only file system" if os.geteuid() == 0 else "Permission denied"
    assert str(info.value).startswith(f"cannot write {target}: {reason} (")
    assert info.value.exit_code == 2 and info.value.path == str(target)
    assert files_in(readonly_folder) == []
    with pytest.raises(OutputError, match=reason):
        check_output_folder(readonly_folder / "out.nc")


def test_a_path_through_a_file_fails_before_the_run_and_leaves_nothing(tmp_path, short_case):
    (tmp_path / "plain.txt").write_text("not a folder")
    out = tmp_path / "plain.txt" / "deeper" / "out.nc"
    res = CliRunner().invoke(app, ["run", str(short_case[0]), "-o", str(out), "-q"])
    assert res.exit_code == 2, res.output
    assert flat(f"cannot write {out}: Not a directory (a part of the path is a file, not a folder)") in flat(res.output)
    assert "steps" not in res.output                              # refused before running
    assert files_in(tmp_path) == ["plain.txt"]


def test_the_check_before_a_run_leaves_no_folder_behind(tmp_path):
    check_output_folder(tmp_path / "a" / "b" / "out.nc")
    assert files_in(tmp_path) == []
    with pytest.raises(OutputError, match="the path is a folder"):
        check_output_folder(tmp_path)


def test_run_into_a_read_only_folder_exits_2(readonly_folder, short_case):
    res = CliRunner().invoke(app, ["run", str(short_case[0]), "-o", str(readonly_folder / "out.nc"), "-q"])
    assert res.exit_code == 2 and flat(f"cannot write {readonly_folder / 'out.nc'}") in flat(res.output)
    assert files_in(readonly_folder) == []


# ---------------------------------------------------------------- a full disk
def _in_child(fn):
    """Run ``fn()`` in a forked child; its return value (or exception) comes back pickled."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:                                          # pragma: no cover  (the child)
        os.close(r)
        try:
            out = ("ok", fn())
        except BaseException as exc:  # noqa: BLE001
            out = ("raised", exc)
        with os.fdopen(w, "wb") as fh:
            pickle.dump(out, fh)
        os._exit(0)
    os.close(w)
    with os.fdopen(r, "rb") as fh:
        data = fh.read()
    os.waitpid(pid, 0)
    return pickle.loads(data)


def _limited(limit, fn):
    def run():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)       # so that write() fails with EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
        return fn()
    return run


@pytest.mark.parametrize("suffix,reason", [(".csv", "File too large"), (".nc", "NetCDF: HDF error")])
def test_a_file_size_limit_gives_one_error_and_no_partial_file(tmp_path, short_case, suffix, reason):
    result = short_case[1]
    target = tmp_path / f"out{suffix}"
    status, exc = _in_child(_limited(20_000, lambda: result.save(target)))
    assert status == "raised" and isinstance(exc, OutputError), exc
    assert str(exc).startswith(f"cannot write {target}: {reason} (")
    assert "bytes written before the failure" in str(exc) and "file size limit of this process: 20000 bytes" in str(exc)
    assert exc.exit_code == 1
    assert files_in(tmp_path) == []


def test_a_full_tmpfs_gives_one_error_and_no_partial_file(tmp_path, short_case):
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    with mounted_tmpfs(tmp_path / "small", "size=16k") as small:
        with pytest.raises(OutputError) as info:
            short_case[1].save(small / "out.nc")
        assert str(info.value).startswith(f"cannot write {small / 'out.nc'}: ")
        assert " bytes free in " in str(info.value) and info.value.exit_code == 1
        assert files_in(small) == []


def test_run_under_a_file_size_limit_exits_1_with_nothing_written(tmp_path, short_case):
    out = tmp_path / "res" / "out.nc"
    status, (code, output) = _in_child(_limited(20_000, lambda: _exit_and_output(
        CliRunner().invoke(app, ["run", str(short_case[0]), "-o", str(out), "-q"]))))
    assert status == "ok" and code == 1, output
    assert "metrovib: cannot write the output" in output
    assert flat(f"cannot write {out}: NetCDF: HDF error") in flat(output) and "Traceback" not in output
    assert files_in(tmp_path) == []


def _exit_and_output(res):
    return res.exit_code, res.output


# ---------------------------------------------------------------- two writers at once
def test_two_processes_writing_one_result_leave_one_complete_file(tmp_path, short_case):
    out = tmp_path / "out" / "same.nc"

    def write(name, scale):
        res = pickle.loads(pickle.dumps(short_case[1]))
        res.name = name
        res.series["contact_force"] = res.series["contact_force"] * scale
        for _ in range(10):
            res.save(out)
    pids = []
    for name, scale in (("A", 1.0), ("B", 2.0)):
        pid = os.fork()
        if pid == 0:                                          # pragma: no cover  (the child)
            try:
                write(name, scale)
            finally:
                os._exit(0 if out.exists() else 1)
        pids.append(pid)
    assert [os.waitstatus_to_exitcode(os.waitpid(p, 0)[1]) for p in pids] == [0, 0]
    ds = metrovib.open_result(out)
    scale = {"A": 1.0, "B": 2.0}[ds.attrs["name"]]
    np.testing.assert_array_equal(ds["contact_force"].values, short_case[1]["contact_force"] * scale)
    assert files_in(tmp_path / "out") == ["same.nc"]


# ---------------------------------------------------------------- Ctrl-C
def test_sigint_inside_the_write_exits_130_and_removes_what_was_written(tmp_path, short_case, monkeypatch):
    import metrovib.results.result as results

    real = results.write_netcdf

    def interrupted_write(path, *args, **kw):
        real(path, *args, **kw)                             # the temporary file is complete ...
        os.kill(os.getpid(), signal.SIGINT)                 # ... when Ctrl-C arrives
        time.sleep(5)
    monkeypatch.setattr(results, "write_netcdf", interrupted_write)
    out = tmp_path / "out.nc"
    res = CliRunner().invoke(app, ["run", str(short_case[0]), "-o", str(out), "-q"])
    assert res.exit_code == 130 and flat("metrovib: interrupted: no output file was written") in flat(res.output)
    assert files_in(tmp_path) == []


def test_sigint_during_the_csv_also_removes_the_netcdf_file(tmp_path, short_case, monkeypatch):
    import metrovib.results.result as results

    def interrupted_csv(path, *args, **kw):
        Path(path).write_text("time,contact_force\n0.0,")       # a partial temporary file
        raise KeyboardInterrupt
    monkeypatch.setattr(results, "write_csv", interrupted_csv)
    res = CliRunner().invoke(app, ["run", str(short_case[0]), "-o", str(tmp_path / "out.nc"), "-q"])
    assert res.exit_code == 130
    assert flat("(removed the ones already written)") in flat(res.output)
    assert files_in(tmp_path) == []


MARKED_RUN = textwrap.dedent("""
    import importlib, sys
    from pathlib import Path
    sim = importlib.import_module("metrovib.simulate")
    real = sim.run_model
    def run_model(model, engine="compiled", progress=None, t_start=None):
        def marked(done, total):
            Path(sys.argv[1]).touch()                       # stepping has started
            if progress:
                progress(done, total)
        return real(model, engine, marked, t_start)
    sim.run_model = run_model
    from metrovib.cli.main import app
    app(sys.argv[2:], prog_name="metrovib")
""")


def test_sigint_while_stepping_exits_130_with_nothing_written(tmp_path):
    case = metrovib.load_case(EXAMPLES / "paper_10ms.toml").updated({"run.x_end": 35.0})   # 30 000 steps
    (tmp_path / "long.toml").write_text(case.to_toml())
    out, mark = tmp_path / "out" / "long.nc", tmp_path / "stepping"
    proc = subprocess.Popen([sys.executable, "-c", MARKED_RUN, str(mark), "run", str(tmp_path / "long.toml"),
                             "-o", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 240
    while not mark.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert mark.exists(), "the run did not start stepping"
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert flat("metrovib: interrupted: no output file was written") in flat(stderr)
    assert "wrote" not in stdout and files_in(tmp_path) == ["long.toml", "stepping"]


# ---------------------------------------------------------------- the result format version
def test_a_result_carries_its_format_version_and_a_newer_one_is_refused(tmp_path, short_case):
    path = short_case[1].save(tmp_path / "r.nc")
    ds = metrovib.open_result(path)
    assert ds.attrs["metrovib_format_version"] == RESULT_FORMAT_VERSION == 1
    newer = ds.copy()
    newer.attrs.update(metrovib_format_version=RESULT_FORMAT_VERSION + 1, metrovib_version="9.0")
    newer.to_netcdf(tmp_path / "newer.nc", engine="netcdf4")
    with pytest.raises(ResultFormatError) as info:
        metrovib.open_result(tmp_path / "newer.nc")
    assert str(info.value) == (
        f"{tmp_path / 'newer.nc'}: metrovib_format_version = 2: the file was written by metrovib 9.0 in result "
        f"format 2; this metrovib ({metrovib.__version__}) reads formats up to 1. Upgrade metrovib (pip install "
        "--upgrade metrovib) to read it.")
    res = CliRunner().invoke(app, ["plot", str(tmp_path / "newer.nc"), "-o", str(tmp_path / "figs")])
    assert res.exit_code == 2 and flat("reads formats up to 1") in flat(res.output)
    assert not (tmp_path / "figs").exists()


def test_a_result_without_the_attribute_is_format_1(tmp_path, short_case):
    ds = short_case[1].to_xarray()
    del ds.attrs["metrovib_format_version"]
    ds.to_netcdf(tmp_path / "old.nc", engine="netcdf4")
    old = metrovib.open_result(tmp_path / "old.nc")
    np.testing.assert_array_equal(old["contact_force"].values, short_case[1]["contact_force"])
    ds.attrs["metrovib_format_version"] = "two"
    ds.to_netcdf(tmp_path / "bad.nc", engine="netcdf4")
    with pytest.raises(ResultFormatError, match=r"metrovib_format_version: 'two' is not a format version "
                                                r"\(allowed: an integer >= 1\)"):
        metrovib.open_result(tmp_path / "bad.nc")


def test_sigint_while_report_runs_its_case_exits_130_and_writes_nothing(tmp_path, short_case, monkeypatch):
    import importlib

    sim = importlib.import_module("metrovib.simulate")

    def interrupted_run(*args, **kw):
        raise KeyboardInterrupt
    monkeypatch.setattr(sim, "simulate", interrupted_run)
    out = tmp_path / "report.html"
    res = CliRunner().invoke(app, ["report", str(short_case[0]), "-o", str(out)])
    assert res.exit_code == 130 and flat("metrovib: interrupted: no output file was written") in flat(res.output)
    assert files_in(tmp_path) == []
