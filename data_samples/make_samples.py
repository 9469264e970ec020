"""Make the small sample series in this folder from stchaos's own systems.

    .venv/bin/python data_samples/make_samples.py

henon_x.npy        5000 iterations of the Hénon map's x (a = 1.4, b = 0.3), after 1000 discarded
lorenz63_xyz.csv   20000 samples of Lorenz-63 (x, y, z) at dt = 0.01, after t = 100 discarded
kymchaos_state.npy the state (eps then rho, 2 x 256 values) of the kymchaos scene (order 4, seed 0) at
                   t = 1100, in its chaotic regime (a few minutes to remake: pass --with-kymchaos)
"""

import sys

from pathlib import Path

import numpy as np

from solvers.schemes import make_stepper
from stchaos.models.systems import get_system

HERE = Path(__file__).resolve().parent


def sample(name, n, dt, every, transient, seed):
    system = get_system(name)
    stepper = make_stepper(system.spec.numerics.scheme, system.kernels, dt)
    y = system.initial_state(np.random.default_rng(seed))
    stepper.advance(y, transient)
    out = np.empty((n, y.size))
    for i in range(n):
        out[i] = y
        stepper.advance(y, every)
    return out


def main():
    henon = sample("henon", 5000, 1.0, 1, 1000, seed=0)
    np.save(HERE / "henon_x.npy", henon[:, 0])
    lorenz = sample("lorenz63", 20000, 0.01, 1, 10000, seed=0)
    header = "t,x,y,z"
    t = 0.01 * np.arange(lorenz.shape[0])
    np.savetxt(HERE / "lorenz63_xyz.csv", np.column_stack([t, lorenz]), delimiter=",", header=header,
               comments="", fmt="%.10g")


def kymchaos_state():
    from stchaos.run.simulate import simulate

    sim = simulate("kymchaos", t_total=1100.0, save_every=50.0, seed=0)
    np.save(HERE / "kymchaos_state.npy", np.concatenate(list(sim.frames[-1])))


if __name__ == "__main__":
    main()
    if "--with-kymchaos" in sys.argv:
        kymchaos_state()
