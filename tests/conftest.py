import os

import numpy as np
import pytest

# The CLI's compile notice (stchaos.cli.install_compile_notice) depends on the state of numba's disk cache;
# off in the tests (also in the CLI subprocesses they start), so that one-line error checks hold on a first run.
os.environ.setdefault("STCHAOS_COMPILE_NOTICE", "0")


@pytest.fixture
def rng():
    """A seeded generator: every test is reproducible."""
    return np.random.default_rng(20261214)
