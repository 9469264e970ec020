"""Interface consistency (issue 14, section 3): defaults in --help, one unit per QR option, one meaning of
--initial, the systems' default numerics, pipes that close early, the compile notice."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import numba
import pytest

from stchaos.cli import COMPILE_NOTICE, build_parser, install_compile_notice, main
from stchaos.cli.common import INITIAL_METAVAR


def _subparsers():
    parser = build_parser()
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices


def test_every_option_states_its_default():
    """Each option's help ends with its default, or says what it defaults to (the system's, the scene's, none),
    or that it is required."""
    missing = []
    for name, sub in _subparsers().items():
        formatter = sub._get_formatter()
        for action in sub._actions:
            if (not action.option_strings or action.help == argparse.SUPPRESS
                    or isinstance(action, (argparse._HelpAction, argparse._StoreTrueAction))):
                continue
            text = formatter._expand_help(action) if action.help else ""
            if action.required or "required" in text:
                continue
            if "default" not in text:
                missing.append(f"{name} {max(action.option_strings, key=len)}")
        sub.format_help()  # every help renders
    assert not missing, f"options whose help does not state their default: {missing}"


def test_given_defaults_are_shown(capsys):
    with pytest.raises(SystemExit):
        main(["subsystems", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "leave out the first N rows (a transient) (default: 0)" in text
    assert "--qr-time T time between QR re-orthonormalisations" in text


def test_initial_is_a_state_file_in_every_command():
    """--initial has one meaning: a file with a state (.h5 simulation, .npy vector); bifurcation's count is
    --n-initial."""
    seen = []
    for name, sub in _subparsers().items():
        for action in sub._actions:
            if "--initial" in action.option_strings and action.help != argparse.SUPPRESS:
                assert action.metavar == INITIAL_METAVAR, name
                assert ".h5" in action.help and ".npy" in action.help, name
                seen.append(name)
            if "--n-initial" in action.option_strings:
                assert name == "bifurcation"
    assert {"spectrum", "simulate", "cost", "subsystems"} <= set(seen) and "bifurcation" not in seen


def test_qr_options_have_one_unit_each():
    for name in ("spectrum", "sweep", "scaling", "subsystems"):
        options = {s: a for a in _subparsers()[name]._actions for s in a.option_strings}
        assert options["--qr-time"].metavar == "T" and options["--qr-every"].metavar == "M", name


def test_qr_time_is_rounded_to_whole_steps(capsys):
    """--qr-time T is a time (the systems' qr_time); --qr-every M the same interval in steps: same run."""
    from stchaos.models.systems import SYSTEMS
    from stchaos.run.settings import SpectrumSettings

    system = SYSTEMS["lorenz63"].build()
    assert SpectrumSettings.resolve(system, qr_time=0.05).qr_every == 5
    assert SpectrumSettings.resolve(system, qr_time=0.014).qr_every == 1
    assert SpectrumSettings.resolve(system, {"qr_every": 3}, qr_time=0.05).qr_every == 5  # the caller wins
    assert SpectrumSettings.resolve(system, {"qr_time": 0.2}).qr_every == 20
    assert SpectrumSettings.resolve(system).qr_every == 10  # the system's qr_time, 0.1
    runs = []
    for option in (["--qr-time", "0.05"], ["--qr-every", "5"]):
        assert main(["spectrum", "lorenz63", *option, "--t-total", "2", "--t-transient", "0", "--t-align", "0",
                     "--json", "--quiet"]) == 0
        runs.append(json.loads(capsys.readouterr().out))
    assert runs[0]["numerics"]["qr_every"] == 5 and runs[0]["exponents"] == runs[1]["exponents"]


def test_qr_time_does_not_apply_to_a_simulation_sweep(tmp_path, capsys):
    assert main(["sweep", "ks", "--measure", "simulate", "--vary", "length=10", "--qr-time", "1",
                 "--out", str(tmp_path / "s.h5")]) == 2
    assert "--qr-time does not apply to --measure simulate" in capsys.readouterr().err


def test_systems_show_their_default_numerics(capsys):
    from stchaos.models.systems import SYSTEMS

    assert main(["systems", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    for name, spec in SYSTEMS.items():
        num = d[name]["numerics"]
        assert num["dt"] == spec.numerics.dt and num["qr_time"] == spec.numerics.qr_time
        assert num["scheme"] == spec.numerics.scheme and 1 <= num["exponents"]
    assert d["lorenz63"]["numerics"]["exponents"] == 3 and d["ks"]["numerics"]["exponents"] == 16
    assert main(["systems"]) == 0
    assert ("default numerics: scheme=rk4, dt=0.01, t_transient=100, t_align=50, t_total=10000, qr_time=0.1, "
            "exponents=3") in capsys.readouterr().out


def test_output_into_a_closed_pipe_ends_quietly():
    """`stchaos ... | head -c 10`: the reader closes the pipe; no BrokenPipeError traceback, exit 141."""
    proc = subprocess.Popen([sys.executable, "-m", "stchaos", "systems", "--json"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.close()  # before the command writes: its first write meets a closed pipe
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141 and err == ""


def _plus_two(x):
    return x + 2


def test_compile_notice_says_when_numba_compiles(monkeypatch, capsys):
    """One line on stderr before the first compilation of a process (not for a function loaded from the disk
    cache), also when stderr is not a terminal; none with --quiet."""
    from solvers.jit import on_compile

    monkeypatch.setenv("STCHAOS_COMPILE_NOTICE", "1")
    try:
        install_compile_notice(quiet=False)
        numba.njit(lambda x: x + 1)(1)  # compiles
        numba.njit(lambda x: x - 1)(1)  # compiles again: still one notice
        assert capsys.readouterr().err.splitlines() == [COMPILE_NOTICE]
        install_compile_notice(quiet=True)
        numba.njit(lambda x: 2 * x)(1)
        assert capsys.readouterr().err == ""
        calls = []
        numba.njit(cache=True)(_plus_two)(1)  # compiled or loaded: now in the disk cache
        on_compile(calls.append)
        numba.njit(cache=True)(_plus_two)(1)  # a new dispatcher loads it from the cache: no compilation
        numba.njit(lambda x: 3 * x)(1)  # compiles
        assert len(calls) == 1 and calls[0].endswith("<lambda>")
    finally:
        on_compile(None)


def test_plot_prints_the_file_it_wrote(tmp_path, capsys):
    """-o DIR (no extension) writes DIR.png, and says so."""
    sim = tmp_path / "ks.h5"
    assert main(["simulate", "ks", "--set", "n=32", "--t-total", "1", "--save-every", "0.25", "--out", str(sim),
                 "--quiet"]) == 0
    capsys.readouterr()
    target = tmp_path / "existdir"
    target.mkdir()
    assert main(["plot", str(sim), "-o", str(target)]) == 0
    printed = capsys.readouterr().out.strip()
    assert printed == str(tmp_path / "existdir.png") and (tmp_path / "existdir.png").stat().st_size > 1000
    assert main(["plot", str(sim), "--kind", "snapshot", "-o", str(tmp_path / "snap.svg")]) == 0
    assert capsys.readouterr().out.strip().endswith("snap.svg")
    assert (tmp_path / "snap.svg").read_text().startswith("<?xml")
