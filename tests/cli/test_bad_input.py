"""Bad input and faults (issue 14, section 4): each an exit status 2 and one line that says what would do.

Every case runs in-process (``stchaos.cli.main``); none computes more than a moment. The memory checks read
the machine's memory, so the tests fix what a run may use (8 GiB) and do not depend on the machine.
"""

from __future__ import annotations

import numpy as np
import pytest

from stchaos.cli import main
from stchaos.errors import InputError

GIB = 2**30


@pytest.fixture
def files(tmp_path):
    """Small bad inputs: scene files, series files."""
    (tmp_path / "params5.toml").write_text('description = "x"\nsystem = "lorenz63"\nparameters = 5\n')
    (tmp_path / "numerics_fast.toml").write_text('description = "x"\nsystem = "lorenz63"\nnumerics = "fast"\n')
    (tmp_path / "seed_neg.toml").write_text('description = "x"\nsystem = "lorenz63"\n[numerics]\nseed = -3\n')
    (tmp_path / "qr_both.toml").write_text('description = "x"\nsystem = "lorenz63"\n[numerics]\nqr_time = 0.1\n'
                                           'qr_every = 5\n')
    (tmp_path / "header_only.csv").write_text("t,x\n")
    (tmp_path / "empty.csv").write_text("")
    (tmp_path / "ragged.csv").write_text("t,x\n0,1\n1,2,3\n2,3\n")
    (tmp_path / "short_row.csv").write_text("t,x\n0,1\n1\n2,3\n")
    np.save(tmp_path / "complex.npy", np.arange(50) * (1 + 1j))
    np.save(tmp_path / "complex_state.npy", np.ones(3) * (1 + 1j))
    np.save(tmp_path / "text_state.npy", np.array(["a", "b", "c"]))
    (tmp_path / "dir").mkdir()
    return tmp_path


@pytest.fixture(autouse=True)
def eight_gib(monkeypatch):
    monkeypatch.setattr("stchaos.run.settings.usable_memory", lambda: 8 * GIB)


def run(capsys, argv):
    try:
        rc = main(argv)
    except SystemExit as exit_:  # argparse's own errors
        rc = exit_.code
    out, err = capsys.readouterr()
    return rc, out, err


CASES = [
    # 1. seeds: numpy's generators take none below 0 (from the command line, a scene, --set)
    (["spectrum", "lorenz63", "--seed", "-1", "--t-total", "1"], "--seed: must be >= 0"),
    (["spectrum", "{d}/seed_neg.toml", "--t-total", "1"], "scene's numerics entry seed (-3) is negative"),
    (["simulate", "kymchaos", "--set", "seed=-3", "--out", "{d}/x.h5"], "seed (-3) is negative"),
    # 2. what cannot fit in memory, or in a step counter, is refused up front with the estimate
    (["spectrum", "lorenz63", "--t-total", "1e8"], "take about 89.4 GiB, more than the 8 GiB"),
    (["spectrum", "lorenz63", "--qr-every", "100000000000000000000", "--t-total", "1e30"],
     "--qr-every 100000000000000000000 steps per QR interval is more than a run can count"),
    (["spectrum", "lorenz63", "--t-total", "1e300"], "use --t-total"),
    (["spectrum", "lorenz63", "--t-transient", "1e300"], "--t-transient 1e+300 is 1e+302 steps"),
    (["spectrum", "lorenz96", "--set", "n=100000000"], "tangent vectors of dimension 100000000"),
    (["simulate", "ks", "--t-total", "1e9", "--out", "{d}/x.h5"], "saved frames"),
    # 5. scene files whose tables are not tables
    (["spectrum", "{d}/params5.toml"], "parameters must be a table"),
    (["spectrum", "{d}/numerics_fast.toml"], "numerics must be a table"),
    (["spectrum", "{d}/qr_both.toml"], "set both qr_time and qr_every"),
    # 8. series files: header only, empty, ragged, complex
    (["estimate", "{d}/header_only.csv"], "header_only.csv has a header but no rows"),
    (["estimate", "{d}/empty.csv"], "is empty"),
    (["estimate", "{d}/ragged.csv"], "ragged.csv line 3 has 3 cells, the header has 2"),
    (["estimate", "{d}/short_row.csv"], "short_row.csv line 3 has 1 cell, the header has 2"),
    (["estimate", "{d}/complex.npy"], "complex.npy holds complex values"),
    (["spectrum", "lorenz63", "--initial", "{d}/complex_state.npy"], "the initial state holds complex values"),
    (["spectrum", "lorenz63", "--initial", "{d}/text_state.npy"], "the initial state must be numbers"),
    # 10. a picture format matplotlib does not write, told before reading anything
    (["plot", "{d}/none.h5", "-o", "{d}/x.xyz"], "matplotlib cannot write '.xyz' files; use one of"),
    # nits: digit-group underscores, checkpoint intervals, --initial as a count
    (["spectrum", "lorenz63", "--set", "rho=2_8"], "parameter rho must be a plain number (no '_' in it)"),
    (["simulate", "kymchaos", "--set", "dt=0_1", "--out", "{d}/x.h5"], "numerics entry dt must be a plain number"),
    (["spectrum", "lorenz63", "--dt", "1_0"], "--dt: not a number"),
    (["spectrum", "lorenz63", "--exponents", "1_0"], "--exponents: not an integer"),
    (["spectrum", "lorenz63", "--checkpoint-every", "0", "--out", "{d}/s.h5"], "--checkpoint-every: must be positive"),
    (["spectrum", "lorenz63", "--checkpoint-every", "-1", "--out", "{d}/s.h5"], "--checkpoint-every: must be positive"),
    (["spectrum", "lorenz63", "--checkpoint-every", "5"], "--checkpoint-every applies with --out"),
    (["simulate", "ks", "--checkpoint-every", "0", "--out", "{d}/x.h5"], "--checkpoint-every: must be positive"),
    (["bifurcation", "galerkin1", "--vary", "zeta1=9:9.5:0.5", "--initial", "1"], "--n-initial N"),
    # the QR interval in one unit per option
    (["spectrum", "lorenz63", "--qr-time", "0.1", "--qr-every", "3"],
     "--qr-every: not allowed with argument --qr-time"),
    (["spectrum", "lorenz63", "--qr-time", "0"], "--qr-time: must be positive"),
    # did you mean
    (["spectrum", "Lorenz63"], "(did you mean 'lorenz63'?)"),
    (["spectrum", "lorenz36"], "(did you mean 'lorenz63' or 'lorenz96'?)"),
    (["spectrum", "lorenz63", "--set", "rh=30"], "unknown parameter 'rh' for lorenz63 (did you mean 'rho'?)"),
    (["simulate", "kymchoas", "--out", "{d}/x.h5"], "(did you mean 'kymchaos'?)"),
    (["simulate", "kymchaos", "--set", "t_totl=3", "--out", "{d}/x.h5"], "(did you mean 't_total'?)"),
    (["spectrun", "lorenz63"], "(did you mean 'spectrum'?)"),
    (["dispersion", "kymchoas"], "(did you mean 'kymchaos'?)"),
    (["subsystems", "kymchoas"], "neither a file nor a scene or system (did you mean 'kymchaos'?)"),
    (["bifurcation", "galerkin3", "--vary", "zeta1=1:2:1"], "(did you mean 'galerkin1' or 'galerkin2'?)"),
    (["estimate", "x.csv", "--method", "rosenstien"], "(did you mean 'rosenstein'?)"),
    (["spectrum", "lorenz63", "--qr-evry", "3"], "unrecognized arguments: --qr-evry 3 (did you mean '--qr-every'?)"),
]


@pytest.mark.parametrize("argv,fragment", CASES, ids=[" ".join(a[:4]) for a, _ in CASES])
def test_bad_input_exits_2_with_one_line(files, capsys, recwarn, argv, fragment):
    rc, out, err = run(capsys, [a.replace("{d}", str(files)) for a in argv])
    lines = err.strip().splitlines()
    assert rc == 2 and out == "", err
    assert len(lines) == 1 and "Traceback" not in err, err
    assert fragment in lines[0], lines[0]
    assert not [w for w in recwarn if "loadtxt" in str(w.message) or "imaginary" in str(w.message)]


def test_the_library_refuses_the_same_with_input_errors(files):
    """The checks live in the library (run.settings, the scene loader, Param.parse): Python callers get them."""
    from stchaos.models.numerics import parse_numeric
    from stchaos.models.scenes import load_scene
    from stchaos.models.systems import SYSTEMS
    from stchaos.run.settings import SpectrumSettings
    from stchaos.run.spectrum import lyapunov_spectrum

    with pytest.raises(InputError, match=r"seed=-1 is negative"):
        lyapunov_spectrum("lorenz63", seed=-1, t_total=1)
    with pytest.raises(InputError, match=r"seed=1.5 must be an integer"):
        lyapunov_spectrum("lorenz63", seed=1.5, t_total=1)
    with pytest.raises(InputError, match=r"parameters must be a table"):
        load_scene(str(files / "params5.toml"))
    with pytest.raises(InputError, match=r"no '_'"):
        SYSTEMS["lorenz63"].params[1].parse("2_8")
    with pytest.raises(InputError, match=r"no '_'"):
        parse_numeric("t_total", "1_0")
    assert SYSTEMS["lorenz63"].params[1].parse("28") == 28.0
    system = SYSTEMS["lorenz63"].build()
    with pytest.raises(InputError, match=r"qr_time= \(a time\) or as qr_every= \(steps\), not both"):
        SpectrumSettings.resolve(system, qr_time=0.05, qr_every=5)
    with pytest.raises(InputError, match=r"t_total=1e\+08 holds 1e\+09 QR intervals"):
        SpectrumSettings.resolve(system, t_total=1e8)


def test_a_run_that_fits_is_not_refused():
    """The estimate is of the run's own arrays: the default run of every system fits in 8 GiB."""
    from stchaos.models.systems import SYSTEMS
    from stchaos.run.settings import SimulationSettings, SpectrumSettings

    for spec in SYSTEMS.values():
        system = spec.build()
        SpectrumSettings.resolve(system)
        SimulationSettings.resolve(system)
