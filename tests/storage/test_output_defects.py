"""Bad outputs and damaged inputs end in one line and exit status 2, checked before anything is computed
(issue 14 §4: items 3, 4, 9, 11, 12 and the nits about ``--out`` and a run that fails in its transient)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

import stchaos
from solvers.lyapunov import EngineState
from stchaos.cli import main
from stchaos.errors import InputError
from stchaos.results import Simulation
from stchaos.storage import output_lock, read_checkpoint, write_checkpoint, write_simulation, write_spectrum

#: a run that would take minutes: an error must come before it starts
LONG = ["--t-total", "100000", "--quiet"]
SHORT = ["--t-total", "2", "--t-transient", "0.1", "--t-align", "0.1", "--quiet"]


def _one_line(capsys, *words) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for word in words:
        assert word in err, err
    return err


def _simulation(path) -> Path:
    """A small simulation file of ks (no run: the frames are made up), its field chunked and compressed."""
    sim = Simulation(system="ks", scene=None, parameters={"length": 10.0, "n": 16}, numerics={"save_every": 0.5},
                     x=(np.arange(16) + 0.5) * 10 / 16, field_names=("u",), times=[0.0, 0.5, 1.0],
                     frames=[np.full((1, 16), float(i)) for i in range(3)], status="complete",
                     settings={"target": "ks", "params": {"n": "16"}, "t_total": 1.0, "save_every": 0.5,
                               "dt": 0.01, "scheme": None, "seed": 0, "initial_state": None})
    return write_simulation(path, sim)


def _damage(path, dataset: str) -> None:
    """Overwrite the stored (compressed) bytes of ``dataset``: the header stays valid, the data does not."""
    with h5py.File(path, "r") as f:
        chunk = f[dataset].id.get_chunk_info(0)
    with open(path, "r+b") as fh:
        fh.seek(chunk.byte_offset)
        fh.write(b"\xff" * chunk.size)


# --- where the output goes ------------------------------------------------------------------------------------

@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_an_output_where_no_file_can_be_created_is_refused_before_computing(capsys):
    assert main(["spectrum", "lorenz63", *LONG, "--out", "/proc/nope.h5"]) == 2
    _one_line(capsys, "cannot write /proc/nope.h5", "no file can be created")


def test_a_directory_as_output_is_refused_and_leaves_nothing_behind(tmp_path, capsys):
    d = tmp_path / "d"
    d.mkdir()
    assert main(["spectrum", "lorenz63", *LONG, "--out", str(d)]) == 2
    _one_line(capsys, "is a directory")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"] and not any(d.iterdir())


def test_an_empty_output_name_is_refused(capsys):
    assert main(["spectrum", "lorenz63", *LONG, "--out", ""]) == 2
    _one_line(capsys, "output file name is empty")


def test_a_file_as_the_outputs_directory_is_called_a_file(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    assert main(["simulate", "ks", *LONG, "--out", str(tmp_path / "f" / "x.h5")]) == 2
    _one_line(capsys, f"{tmp_path / 'f'} is a file, not a directory")
    assert main(["simulate", "ks", *LONG, "--out", str(tmp_path / "missing" / "x.h5")]) == 2
    _one_line(capsys, "does not exist")


def test_a_file_that_is_not_an_stchaos_file_of_the_same_kind_is_not_overwritten(tmp_path, capsys):
    notes = tmp_path / "notes.h5"
    notes.write_text("my notes")
    assert main(["spectrum", "lorenz63", *LONG, "--out", str(notes)]) == 2
    _one_line(capsys, "not an stchaos HDF5 file", "not overwritten")
    assert notes.read_text() == "my notes"
    sim = _simulation(tmp_path / "sim.h5")
    before = sim.read_bytes()
    assert main(["spectrum", "lorenz63", *LONG, "--out", str(sim)]) == 2
    _one_line(capsys, "is a simulation file", "'stchaos spectrum'")
    assert sim.read_bytes() == before
    with pytest.raises(InputError, match="not overwritten"):  # the library refuses as well
        write_spectrum(notes, None)


def test_a_file_of_the_same_kind_is_replaced(tmp_path, capsys):
    out = tmp_path / "run.h5"
    for _ in range(2):
        assert main(["spectrum", "lorenz63", *SHORT, "--out", str(out)]) == 0
    with h5py.File(out, "r") as f:
        assert f.attrs["status"] == "complete"


# --- one run per output ---------------------------------------------------------------------------------------

def test_an_output_another_live_run_is_writing_is_refused_naming_its_process(tmp_path, capsys):
    out = tmp_path / "run.h5"
    holder = ("import sys, time\nfrom stchaos.storage.lock import output_lock\n"
              "with output_lock(sys.argv[1]):\n    print('held', flush=True)\n    time.sleep(120)\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(stchaos.__file__).resolve().parents[1]),
                                                        os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen([sys.executable, "-c", holder, str(out)], stdout=subprocess.PIPE, env=env)
    try:
        assert proc.stdout.readline().strip() == b"held"
        assert main(["spectrum", "lorenz63", *LONG, "--out", str(out)]) == 2
        _one_line(capsys, "is being written by another run", f"process {proc.pid}")
        assert not out.exists()
    finally:
        proc.kill()
        proc.wait()
        proc.stdout.close()
    # its process gone, the lock is free (the system released it with the process), though the file remains
    assert (tmp_path / "run.h5.lock").exists()
    assert main(["spectrum", "lorenz63", *SHORT, "--out", str(out)]) == 0
    assert out.exists() and not (tmp_path / "run.h5.lock").exists()


def test_a_stale_lock_file_of_a_dead_process_is_taken_over(tmp_path):
    out = tmp_path / "run.h5"
    (tmp_path / "run.h5.lock").write_text("999999999 somewhere\n")
    with output_lock(out):
        assert (tmp_path / "run.h5.lock").read_text().split()[0] == str(os.getpid())
        with output_lock(out):  # reentrant within a process
            pass
        assert (tmp_path / "run.h5.lock").exists()
    assert not (tmp_path / "run.h5.lock").exists()


# --- damaged inputs -------------------------------------------------------------------------------------------

@pytest.fixture
def damaged(tmp_path):
    path = _simulation(tmp_path / "damaged.h5")
    _damage(path, "u")
    with h5py.File(path, "r") as f, pytest.raises(OSError):  # the header is fine, the data is not
        f["u"][()]
    return path


@pytest.mark.parametrize("argv", [
    ["plot", "{file}", "-o", "{dir}/k.png"],
    ["subsystems", "{file}", "--field", "u", "--sizes", "1,2"],
    ["spectrum", "ks", "--set", "n=16", "--initial", "{file}", *LONG],
    ["simulate", "--resume", "{file}", "--quiet"],
], ids=["plot", "subsystems", "spectrum --initial", "simulate --resume"])
def test_a_damaged_hdf5_file_is_one_line(damaged, argv, capsys):
    argv = [a.replace("{file}", str(damaged)).replace("{dir}", str(damaged.parent)) for a in argv]
    assert main(argv) == 2
    _one_line(capsys, str(damaged), "damaged")


def _checkpoint(path, state=None, **settings) -> Path:
    settings = {"target": "lorenz63", "params": {}, "exponents": 3, "dt": 0.01, "t_transient": 1.0, "t_align": 1.0,
                "t_total": 2.0, "qr_every": 10, "seed": 0, "tol": None, "scheme": None, "initial_state": None,
                **settings}
    if state is None:
        state = EngineState("transient", 0, np.array([1.0, 1.0, 20.0]), np.zeros((3, 0)), np.zeros((20, 3)),
                            np.zeros(20))
    return write_checkpoint(path, settings, state)


def test_a_checkpoint_whose_settings_are_not_json_is_one_line(tmp_path, capsys):
    path = _checkpoint(tmp_path / "run.h5")
    with h5py.File(path, "a") as f:
        f.attrs["settings_json"] = '{"target": "lorenz63", '
    assert main(["spectrum", "--resume", str(path), "--quiet"]) == 2
    _one_line(capsys, "settings_json", "not valid JSON")
    with pytest.raises(InputError, match="not valid JSON"):
        read_checkpoint(path)


def test_a_run_that_fails_in_its_transient_leaves_its_file_saying_failed(tmp_path, capsys):
    state = EngineState("transient", 0, np.full(3, 1e300), np.zeros((3, 0)), np.zeros((20, 3)), np.zeros(20))
    path = _checkpoint(tmp_path / "run.h5", state)
    assert main(["spectrum", "--resume", str(path), "--quiet"]) == 2
    _one_line(capsys, "non-finite during the transient")
    with h5py.File(path, "r") as f:
        assert f.attrs["status"].startswith("failed: the state became non-finite during the transient")
        assert "checkpoint" in f  # what it had is kept
    settings, kept = read_checkpoint(path)
    assert kept.phase == "transient" and json.dumps(settings)
