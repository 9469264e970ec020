"""One small run per file kind, shared by the layout pins (test_file_layout) and the netCDF tests (test_netcdf)."""

from __future__ import annotations

import contextlib
import io
import json

import pytest

from stchaos.cli import main

RUNS = {
    "spectrum": ["spectrum", "lorenz63", "--t-total", "20", "--t-transient", "1", "--t-align", "1",
                 "--out", "{dir}/spectrum.h5", "--json", "--quiet"],
    "simulate ks": ["simulate", "ks", "--set", "n=32", "--t-total", "2", "--save-every", "0.5",
                    "--out", "{dir}/ks.h5", "--json", "--quiet"],
    "simulate elastomer": ["simulate", "segregated", "--set", "n=32", "--t-total", "1", "--save-every", "0.5",
                           "--out", "{dir}/elastomer.h5", "--json", "--quiet"],
    "scaling": ["scaling", "ks", "--lengths", "8,10", "--exponents", "2", "--t-total", "5", "--t-transient", "1",
                "--t-align", "1", "--out", "{dir}/scaling.h5", "--json", "--quiet"],
    "sweep spectrum": ["sweep", "lorenz63", "--vary", "rho=28,30", "--t-total", "5", "--t-transient", "1",
                       "--t-align", "1", "--workers", "1", "--out", "{dir}/sweep.h5", "--json", "--quiet"],
    "sweep simulate": ["sweep", "ks", "--measure", "simulate", "--vary", "length=10", "--set", "n=32", "--t-total",
                       "1", "--workers", "1", "--out", "{dir}/sweep_sim.h5", "--json", "--quiet"],
}


class Files:
    """Each run once, on demand; ``files[run]`` is (path of its file, its --json output)."""

    def __init__(self, directory):
        self.dir = directory
        self.done = {}

    def argv(self, run) -> list[str]:
        return [a.replace("{dir}", str(self.dir)) for a in RUNS[run]]

    def __getitem__(self, run):
        argv = self.argv(run)
        if run not in self.done:
            try:
                out = io.StringIO()
                with contextlib.redirect_stdout(out):
                    assert main(argv) == 0, run
                self.done[run] = (argv[argv.index("--out") + 1], json.loads(out.getvalue()))
            except Exception as err:  # a crash is reported by every test of the run, but runs once
                self.done[run] = err
                raise
        if isinstance(self.done[run], Exception):
            pytest.fail(f"stchaos {' '.join(argv)} raised {self.done[run]!r} (in an earlier test)")
        return self.done[run]


@pytest.fixture(scope="session")
def files(tmp_path_factory):
    return Files(tmp_path_factory.mktemp("file_layout"))
