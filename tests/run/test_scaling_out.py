"""`stchaos scaling --out`: the file is written after every length, keeps what a failed run computed,
and a rerun with the same settings reuses its lengths (resume, extend) instead of recomputing them."""

import dataclasses
import json

import h5py
import numpy as np
import pytest

import stchaos.run.spectrum as api
from stchaos.cli import main
from stchaos.errors import IntegrationError, InputError
from stchaos.run.size_scaling import size_scaling

# small Kuramoto-Sivashinsky runs (about a second per length)
RUN = ["--exponents", "3", "--t-total", "30", "--t-transient", "5", "--t-align", "5", "--seed", "1"]
KW = dict(exponents=3, t_total=30.0, t_transient=5.0, t_align=5.0, seed=1)


def _strict_json(text):
    def refuse(name):
        raise AssertionError(f"{name} in the JSON")
    return json.loads(text, parse_constant=refuse)


def test_out_file_then_resume_and_extend(tmp_path, capsys):
    out = tmp_path / "scaling.h5"
    assert main(["scaling", "ks", "--lengths", "16,22", *RUN, "--out", str(out), "--json"]) == 0
    first = _strict_json(capsys.readouterr().out)  # two lengths: the fit has no error bars (None, not NaN)
    assert first["fits"]["ks_entropy"]["slope_stderr"] is None and first["reused"] == []
    with h5py.File(out, "r") as f:
        assert f.attrs["status"] == "complete" and sorted(g for g in f if g.startswith("L=")) == ["L=16", "L=22"]
        np.testing.assert_array_equal(f["L=22/exponents"][()], first["exponents"][1])
    # extend to a third length: 16 and 22 are read back, not recomputed; 28 equals a run of its own
    assert main(["scaling", "ks", "--lengths", "16,22,28", *RUN, "--out", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    second = _strict_json(captured.out)
    assert second["reused"] == [16.0, 22.0] and "reused 2 length(s)" in captured.err
    assert second["exponents"][:2] == first["exponents"]
    alone = size_scaling("ks", lengths=[22, 28], **KW)
    np.testing.assert_array_equal(second["exponents"][2], alone.spectra[1].exponents)
    assert second["fits"]["ks_entropy"]["slope_stderr"] is not None
    with h5py.File(out, "r") as f:
        assert sorted(g for g in f if g.startswith("L=")) == ["L=16", "L=22", "L=28"]
        assert f.attrs["status"] == "complete" and list(f["length"][()]) == [16.0, 22.0, 28.0]


def test_out_file_of_other_settings_is_refused(tmp_path, capsys):
    out = tmp_path / "scaling.h5"
    size_scaling("ks", lengths=[16, 22], out=out, **KW)
    before = out.read_bytes()
    assert main(["scaling", "ks", "--lengths", "16,22", *RUN[:-1], "2", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "other settings" in err and "seed" in err
    assert out.read_bytes() == before  # nothing lost
    with pytest.raises(InputError, match="holds lengths 22 that lengths= leaves out"):
        size_scaling("ks", lengths=[16, 28], out=out, **KW)  # rewriting the file would lose L = 22
    assert out.read_bytes() == before
    with pytest.raises(InputError, match="same to 6 significant digits"):
        size_scaling("ks", lengths=[100.0001, 100.0002], **KW)
    with pytest.raises(InputError, match="not one written by 'stchaos scaling'"):
        other = tmp_path / "other.h5"
        with h5py.File(other, "w") as f:
            f.attrs["kind"] = "simulation"
        size_scaling("ks", lengths=[16, 22], out=other, **KW)


def test_failed_length_keeps_the_lengths_before(tmp_path, monkeypatch, capsys):
    """A length that blows up (here made to, at L = 22, after computing its spectrum) leaves a file with
    the complete lengths and the failed one's partial spectrum; the rerun recomputes only that one."""
    real = api.lyapunov_spectrum

    def failing(target, params, **kw):
        res = real(target, params, **kw)
        if params["length"] == 22:
            err = IntegrationError("state not finite at t = 12", 12.0, 40)
            err.partial = dataclasses.replace(res, status="failed: state not finite at t = 12")
            raise err
        return res

    monkeypatch.setattr(api, "lyapunov_spectrum", failing)
    out = tmp_path / "scaling.h5"
    assert main(["scaling", "ks", "--lengths", "16,22,28", *RUN, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "length 22: state not finite at t = 12" in err and f"the 1 complete length is in {out}" in err
    with h5py.File(out, "r") as f:
        assert f.attrs["status"].startswith("failed: length 22")
        assert f["L=16"].attrs["status"] == "complete" and f["L=22"].attrs["status"].startswith("failed")
        assert "L=28" not in f
        assert json.loads(f.attrs["summary_json"])["lengths"] == [16.0]
    monkeypatch.setattr(api, "lyapunov_spectrum", real)
    res = size_scaling("ks", lengths=[16, 22, 28], out=out, **KW)
    assert res.reused == [16.0]
    np.testing.assert_array_equal(res.spectra[1].exponents, size_scaling("ks", lengths=[16, 22], **KW).spectra[1].exponents)


def test_repeated_lengths_count_once():
    res = size_scaling("ks", lengths=[22, 16, 22], **KW)
    assert res.lengths == [16.0, 22.0] and len(res.spectra) == 2 and res.fits["ks_entropy"] is not None
