"""Parameter sweeps on dask.distributed (stchaos.run.sweep, ``stchaos sweep``) and size scaling on a cluster."""

import json
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from stchaos import cli
import stchaos.run.cluster as cluster_mod
from stchaos.errors import InputError
from stchaos.cli.parsing import parse_vary
from stchaos.run.grid import build_points
from stchaos.run.sweep import sweep

CHEAP = dict(t_total=50.0, t_transient=5.0, t_align=5.0)  # lorenz63: a few ms per point once loaded


# --- (1) the grid and its errors ----------------------------------------------------------------------------

def test_range_includes_stop_on_the_grid_without_round_off():
    name, values = parse_vary("a=0:1:0.1")
    assert name == "a"
    assert len(values) == 11 and values[-1] == 1.0 and values[3] == 0.3  # not 0.30000000000000004
    assert parse_vary("rho = 28:30:0.5") == ("rho", [28.0, 28.5, 29.0, 29.5, 30.0])
    assert parse_vary("a=0:0.95:0.1")[1][-1] == 0.9  # STOP off the grid: not included
    assert parse_vary("a=2:2:1") == ("a", [2.0])
    assert parse_vary("n=32:128:32") == ("n", [32.0, 64.0, 96.0, 128.0])


def test_lists_keep_order_and_strings():
    assert parse_vary("a=1.4,1.3") == ("a", [1.4, 1.3])
    assert parse_vary("viscosity=true,false") == ("viscosity", ["true", "false"])


@pytest.mark.parametrize("text, fragment", [
    ("rho", "NAME=START:STOP:STEP or NAME=V1,V2"),
    ("rho=", "NAME=START:STOP:STEP or NAME=V1,V2"),
    ("=1,2", "NAME=START:STOP:STEP or NAME=V1,V2"),
    ("rho=1:2", "three numbers"),
    ("rho=a:b:c", "must be numbers"),
    ("rho=1:2:0", "STEP must be positive"),
    ("rho=1:2:-0.5", "STEP must be positive"),
    ("rho=2:1:0.5", "empty grid"),
    ("rho=0:inf:1", "finite"),
    ("rho=1,,2", "empty value"),
    ("rho=1,1.0", "repeated"),
    ("rho=0:1:1e-9", "too many"),
])
def test_vary_syntax_errors(text, fragment):
    with pytest.raises(InputError, match=fragment):
        parse_vary(text)


def test_grid_is_cartesian_with_canonical_values_and_group_names():
    tasks = build_points("lorenz63", {"rho": [28.0, 30.0], "seed": [0.0, 1.0]}, measure="spectrum")
    assert [t.group for t in tasks] == ["rho=28,seed=0", "rho=28,seed=1", "rho=30,seed=0", "rho=30,seed=1"]
    assert tasks[1].values == {"rho": 28.0, "seed": 1} and isinstance(tasks[1].numerics["seed"], int)
    ks = build_points("ks", {"n": [64.0]}, measure="simulate", numerics={"t_total": 4.0})
    assert ks[0].values == {"n": 64} and ks[0].group == "n=64" and ks[0].numerics == {"t_total": 4.0}


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(vary={"foo": [1, 2]}), "cannot vary 'foo'"),
    (dict(vary={"rho": [1, 2]}, params={"rho": "3"}), "both varied"),
    (dict(vary={"rho": [1, 2]}, params={"bogus": "3"}), "unknown parameter 'bogus'"),
    (dict(vary={"rho": [28], "dt": [0.01, 0.0]}), "point rho=28,dt=0.0: dt must be a positive"),
    (dict(vary={"rho": [28, 29]}, numerics={"t_total": 0.1}), "shorter than 4 QR intervals"),
    (dict(vary={"rho": [28]}, measure="simulate", numerics={"exponents": 2}), "does not apply to measure simulate"),
    (dict(vary={"rho": []}), "no values"),
    (dict(vary={"rho": [28.0, 28]}), "appears twice"),
])
def test_point_errors(kwargs, fragment):
    with pytest.raises(InputError, match=fragment):
        build_points("lorenz63", **kwargs)


# --- (4) CLI user errors: exit 2, one line, no cluster started, no file ---------------------------------------

@pytest.mark.parametrize("args, fragment", [
    (["--vary", "rho=1:2:0"], "STEP must be positive"),
    (["--vary", "rho"], "NAME=START:STOP:STEP"),
    (["--vary", "zeta1=1,2"], "cannot vary 'zeta1'"),
    (["--vary", "rho=2:1:1"], "empty grid"),
    (["--vary", "rho=1,2", "--vary", "rho=3"], "given twice"),
    (["--vary", "rho=1,2", "--workers", "0"], "workers must be a positive integer"),
    (["--vary", "rho=1,2", "--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"], "has its own"),
    (["--vary", "rho=1,2", "--measure", "simulate", "--exponents", "2"], "does not apply to --measure simulate"),
    (["--vary", "rho=-1e9,2", "--dt", "-1"], "dt must be a positive"),
    (["--vary", "rho=1,2", "--measure", "bogus"], "invalid choice"),
])
def test_cli_user_errors_exit_2_with_one_line(args, fragment, tmp_path, capsys, monkeypatch):
    def no_cluster(*a, **k):
        raise AssertionError("a cluster was started before the input was validated")

    monkeypatch.setattr(cluster_mod, "dask_client", no_cluster)
    out = tmp_path / "s.h5"
    try:
        rc = cli.main(["sweep", "lorenz63", *args, "--t-total", "50", "--out", str(out)])
    except SystemExit as exc:  # argparse's own errors
        rc = exc.code
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and fragment in err
    assert not out.exists()


def test_cli_refuses_a_file_of_another_sweep(tmp_path, capsys, monkeypatch):
    from stchaos import storage

    monkeypatch.setattr(cluster_mod, "dask_client", lambda *a, **k: (_ for _ in ()).throw(AssertionError()))
    out = tmp_path / "s.h5"
    settings = {"target": "lorenz63", "measure": "spectrum", "vary": ["rho"], "params": {}, "numerics": {"t_total": 50.0}}
    storage.write_sweep_points(out, settings, [], "spectrum")
    before = out.read_bytes()
    rc = cli.main(["sweep", "lorenz63", "--vary", "rho=1,2", "--t-total", "60", "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and "other settings" in err and "t_total" in err
    assert out.read_bytes() == before
    (tmp_path / "plain.h5").write_text("not hdf5")
    assert cli.main(["sweep", "lorenz63", "--vary", "rho=1,2", "--out", str(tmp_path / "plain.h5")]) == 2
    assert "not an stchaos HDF5 file" in capsys.readouterr().err


# --- (2) interrupted and rerun: only the unfinished point is computed ----------------------------------------

class _Stop(Exception):
    pass


def _group(path, name):
    with h5py.File(path, "r") as f:
        g = f[name]
        return dict(g.attrs), g["exponents"][()], g["local_exponents"][()]


def test_interrupted_sweep_resumes_with_only_the_missing_point(tmp_path):
    out = tmp_path / "sweep.h5"
    stored = []

    def stop_after_first(record):
        stored.append(record.group)
        raise _Stop

    with pytest.raises(_Stop):
        sweep("lorenz63", {"rho": [28.0, 30.0]}, out=out, workers=2, on_point=stop_after_first, **CHEAP)
    assert len(stored) == 1
    with h5py.File(out, "r") as f:
        assert [k for k in f] == stored and f[stored[0]].attrs["status"] == "complete"
    first = _group(out, stored[0])

    plans = []
    res = sweep("lorenz63", {"rho": [28.0, 30.0]}, out=out, workers=2, on_plan=lambda c, s: plans.append((c, s)),
                **CHEAP)
    assert plans == [(1, 1)]
    assert (res.computed, res.skipped, res.n_failed) == (1, 1, 0)
    by_group = {p.group: p for p in res.points}
    assert by_group[stored[0]].computed is False
    other = ({"rho=28", "rho=30"} - set(stored)).pop()
    assert by_group[other].computed is True and by_group[other].status == "complete"
    again = _group(out, stored[0])
    assert again[0] == first[0]  # the same attributes: created, wall_s, summary_json untouched
    np.testing.assert_array_equal(again[1], first[1])
    np.testing.assert_array_equal(again[2], first[2])
    # the stored exponents are those of a plain spectrum at that point
    from stchaos import lyapunov_spectrum

    ref = lyapunov_spectrum("lorenz63", {"rho": float(other.split("=")[1])}, **CHEAP)
    np.testing.assert_array_equal(_group(out, other)[1], ref.exponents)
    assert by_group[other].max_exponent == ref.exponents[0]
    # a third run computes nothing and starts no cluster
    res = sweep("lorenz63", {"rho": [28.0, 30.0]}, out=out, **CHEAP)
    assert (res.computed, res.skipped) == (0, 2) and res.to_dict()["scheduler"] is None


def test_killed_cli_sweep_leaves_a_readable_file_and_resumes(tmp_path):
    """SIGKILL the whole process group once the file holds a finished point; the rerun computes the rest."""
    out = tmp_path / "killed.h5"
    cmd = [sys.executable, "-m", "stchaos", "sweep", "lorenz63", "--vary", "rho=28,29,30", "--t-total", "20000",
           "--workers", "1", "--out", str(out), "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if out.exists():
                break
            time.sleep(0.01)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
        proc.stderr.close()
    assert out.exists(), "no point finished within 120 s"
    with h5py.File(out, "r") as f:
        done = {k: f[k]["exponents"][()] for k in f if f[k].attrs["status"] == "complete"}
    assert 1 <= len(done) < 3
    run = subprocess.run([*cmd[:-1], "--json"], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    d = json.loads(run.stdout)
    assert (d["skipped"], d["computed"], d["n_failed"]) == (len(done), 3 - len(done), 0)
    with h5py.File(out, "r") as f:
        assert sorted(f) == ["rho=28", "rho=29", "rho=30"]
        for k, exps in done.items():
            np.testing.assert_array_equal(f[k]["exponents"][()], exps)


# --- (3) failing points, an existing cluster, simulate, size scaling -----------------------------------------

@pytest.fixture(scope="module")
def cluster_address():
    with cluster_mod.local_cluster(2) as cluster:
        yield cluster.scheduler_address


def test_failing_point_is_recorded_and_others_finish(tmp_path, cluster_address):
    out = tmp_path / "fail.h5"
    res = sweep("lorenz63", {"dt": [0.01, 0.5, 0.005]}, out=out, scheduler=cluster_address, **CHEAP)
    status = {p.group: p.status for p in res.points}
    assert status["dt=0.01"] == status["dt=0.005"] == "complete"
    assert status["dt=0.5"].startswith("failed: ") and "non-finite" in status["dt=0.5"]
    d = res.to_dict()
    assert d["n_failed"] == 1 and d["scheduler"] == cluster_address and d["workers"] is None
    assert [p["max_exponent"] is None for p in d["points"]] == [False, True, False]
    with h5py.File(out, "r") as f:
        assert f["dt=0.5"].attrs["status"] == status["dt=0.5"]
        assert json.loads(f["dt=0.5"].attrs["point_json"]) == {"dt": 0.5}
        assert json.loads(f["dt=0.01"].attrs["summary_json"])["numerics"]["dt"] == 0.01
        assert f["dt=0.005"]["exponents"].shape == (3,)
    # failed points count as finished, unless retried
    again = sweep("lorenz63", {"dt": [0.01, 0.5, 0.005]}, out=out, scheduler=cluster_address, **CHEAP)
    assert (again.computed, again.skipped, again.n_failed) == (0, 3, 1)
    retry = sweep("lorenz63", {"dt": [0.01, 0.5, 0.005]}, out=out, scheduler=cluster_address, retry_failed=True,
                  **CHEAP)
    assert (retry.computed, retry.skipped, retry.n_failed) == (1, 2, 1)


def test_worker_exception_is_a_failed_point(tmp_path, cluster_address, monkeypatch):
    """Any exception in the worker (here a task that cannot even be unpickled there) is recorded."""
    tasks = build_points("lorenz63", {"rho": [28.0, 29.0]}, numerics=CHEAP)
    tasks[1].params["rho"] = _Unpicklable()
    outcomes = cluster_mod.run_points("lorenz63", tasks, scheduler=cluster_address)
    assert outcomes[0].status == "complete"
    assert outcomes[1].status.startswith("failed: ") and outcomes[1].result is None


def test_compute_point_turns_any_exception_into_a_status():
    import dataclasses

    from stchaos.run.measures import SPECTRUM

    def broken(*args, **kwargs):
        raise ZeroDivisionError("division by zero somewhere deep")

    outcome = cluster_mod.compute_point("lorenz63", {}, {}, dataclasses.replace(SPECTRUM, compute=broken))
    assert outcome.status == "failed: ZeroDivisionError: division by zero somewhere deep"
    assert outcome.error_type == "ZeroDivisionError" and outcome.result is None


class _Unpicklable(float):
    def __reduce__(self):
        return (_explode, ())


def _explode():
    raise RuntimeError("cannot rebuild this value")


def test_simulate_sweep_writes_the_simulation_layout(tmp_path, cluster_address):
    out = tmp_path / "sim.h5"
    res = sweep("ks", {"length": [16.0, 22.0]}, {"n": "32"}, measure="simulate", scheduler=cluster_address, out=out,
                t_total=4.0, save_every=1.0)
    assert res.n_failed == 0
    with h5py.File(out, "r") as f:
        assert sorted(f) == ["length=16", "length=22"]
        g = f["length=22"]
        assert g.attrs["kind"] == "simulation" and g.attrs["length"] == 22.0
        assert g["u"].shape == (5, 32) and g["t"][-1] == 4.0
        assert g["x"][-1] == pytest.approx(22.0 * (31.5 / 32))
        assert g["parameters"].attrs["n"] == 32


def test_size_scaling_on_a_cluster_equals_the_sequential_run(cluster_address, tmp_path):
    from stchaos.run.size_scaling import size_scaling

    kw = dict(lengths=[16, 22], exponents=3, t_total=30.0, t_transient=5.0, t_align=5.0)
    seq = size_scaling("ks", **kw)
    seen = []
    out = tmp_path / "scaling.h5"
    dist = size_scaling("ks", scheduler=cluster_address, progress=lambda *a: seen.append(a), out=out, **kw)
    assert dist.grid_points == seq.grid_points == [93, 128]
    for a, b in zip(seq.spectra, dist.spectra):
        np.testing.assert_array_equal(a.exponents, b.exponents)
    assert seen[-1] == ("lengths", 2, 2)
    # the cluster's file is resumed in process: nothing recomputed, the same spectra
    again = size_scaling("ks", out=out, **kw)
    assert again.reused == [16.0, 22.0]
    for a, b in zip(seq.spectra, again.spectra):
        np.testing.assert_array_equal(a.exponents, b.exponents)
    with pytest.raises(InputError, match="has its own"):
        size_scaling("ks", scheduler=cluster_address, workers=2, **kw)


def test_cli_json_summary_and_failure_line(tmp_path):
    out = tmp_path / "cli.h5"
    run = subprocess.run([sys.executable, "-m", "stchaos", "sweep", "lorenz63", "--vary", "dt=0.01,0.5",
                          "--t-total", "50", "--workers", "1", "--out", str(out), "--json"],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    d = json.loads(run.stdout)
    assert d["n_points"] == 2 and d["computed"] == 2 and d["n_failed"] == 1 and d["workers"] == 1
    assert d["vary"] == {"dt": [0.01, 0.5]}
    assert [p["status"] == "complete" for p in d["points"]] == [True, False]
    assert d["points"][0]["max_exponent"] > 0.5 and d["points"][0]["wall_s"] > 0
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "1 of 2 points failed" in lines[0]


# --- (5) a resume with a changed grid: points are reused only where their values are equal ----------------------

def test_resume_with_another_grid_reuses_only_points_of_equal_values(tmp_path, cluster_address):
    out = tmp_path / "grid.h5"
    sweep("lorenz63", {"rho": [28.0, 29.0]}, out=out, scheduler=cluster_address, **CHEAP)
    with h5py.File(out, "r") as f:
        e29 = f["rho=29"]["exponents"][()]
    res = sweep("lorenz63", {"rho": [28.0, 30.0]}, out=out, scheduler=cluster_address, **CHEAP)
    assert [(p.group, p.computed) for p in res.points] == [("rho=28", False), ("rho=30", True)]
    # 29 + 1e-12 agrees with 29 in the 12 digits a group name used to keep: another point all the same
    near = 29.000000000001
    res = sweep("lorenz63", {"rho": [near]}, out=out, scheduler=cluster_address, **CHEAP)
    assert (res.computed, res.skipped) == (1, 0) and res.points[0].values == {"rho": near}
    with h5py.File(out, "r") as f:
        groups = {k: json.loads(f[k].attrs["point_json"])["rho"] for k in f}
        np.testing.assert_array_equal(f["rho=29"]["exponents"][()], e29)  # the old point kept as it was
        assert json.loads(f.attrs["grid_json"]) == {"rho": [near]}  # the grid of the last call that wrote
    assert groups == {"rho=28": 28.0, "rho=29": 29.0, "rho=30": 30.0, f"rho={near!r}": near}


def test_old_file_whose_group_name_holds_other_values(tmp_path, monkeypatch):
    """Files written before the group names kept every digit: a point is found by its values, and a grid
    point whose name is taken by other values is an error, before any cluster starts."""
    from stchaos import storage

    monkeypatch.setattr(cluster_mod, "dask_client", lambda *a, **k: (_ for _ in ()).throw(AssertionError()))
    out = tmp_path / "old.h5"
    settings = {"target": "lorenz63", "measure": "spectrum", "vary": ["rho"], "params": {},
                "numerics": {"t_total": 50.0}}
    attrs = {"status": "complete", "point_json": json.dumps({"rho": 30.0000000000001}), "wall_s": 1.0}
    storage.write_sweep_points(out, settings, [("rho=30", attrs, None)], "spectrum")  # no grid_json: an old file
    before = out.read_bytes()
    res = sweep("lorenz63", {"rho": [30.0000000000001]}, out=out, t_total=50.0)
    assert (res.computed, res.skipped) == (0, 1) and res.points[0].group == "rho=30"
    with pytest.raises(InputError, match="rho=30 holds rho=30.0000000000001"):
        sweep("lorenz63", {"rho": [30.0]}, out=out, t_total=50.0)
    assert out.read_bytes() == before
