"""Closures built by one factory never share compiled code through numba's disk cache.

numba names compiled functions by qualname and a per-process counter; two
variants of a factory's closure compiled in two fresh processes get the same
name, and loading both from the cache into a third process used to run the
first one's code for both (found with the elastomer's periodic and no-flux
kernels). solvers.jit gives every closure a name that digests what it captures.
"""

import subprocess
import sys
import textwrap

RUN = textwrap.dedent('''
    import sys
    import numpy as np
    from stchaos.models.systems import get_system
    from solvers.schemes import make_stepper

    for bc in sys.argv[1:]:
        system = get_system("elastomer", {"n": 8, "length": 6.0, "bc": bc})
        x = np.arange(8) / 8
        y = np.concatenate([0.3 * np.cos(2 * np.pi * x) + 0.1 * np.sin(4 * np.pi * x), 5.0 + np.cos(2 * np.pi * x)])
        stepper = make_stepper("rk4", system.kernels, 1e-3)
        stepper.advance(y, 50)
        print(bc, stepper._kernel.stats.cache_hits.total(), repr(y.sum() + (y ** 2).sum()))
''')


def _run(args, env):
    import os

    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    out = subprocess.run([sys.executable, "-c", RUN, *args], cwd=root, env=env, capture_output=True, text=True,
                         timeout=600, check=True).stdout
    return {line.split()[0]: line.split()[1:] for line in out.splitlines()}


def test_variants_cached_by_separate_processes_stay_distinct(tmp_path):
    """The periodic and no-flux elastomer kernels, each compiled first thing in a fresh process,
    then both loaded from the cache into a third: each must still run its own code."""
    import os

    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    alone = {**_run(["periodic"], env), **_run(["no-flux"], env)}
    both = _run(["periodic", "no-flux"], env)
    assert both["periodic"][0] == "1" and both["no-flux"][0] == "1"  # both came from the disk cache
    assert both["periodic"][1] == alone["periodic"][1]
    assert both["no-flux"][1] == alone["no-flux"][1]
    assert alone["periodic"][1] != alone["no-flux"][1]


def test_unique_name_digests_captured_values():
    from solvers.jit import unique_name

    def factory(flag):
        def f():
            return flag
        return unique_name(f)

    assert factory(True).__qualname__ != factory(False).__qualname__
    assert factory(True).__qualname__ == factory(True).__qualname__
