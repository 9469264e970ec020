"""Pictures, one module per family; matplotlib is set up once, in :mod:`stchaos.plots.backend`."""
