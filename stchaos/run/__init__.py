"""Workflows: what a run computes, on top of the models and the numerical core.

``settings`` (typed, validated run settings), ``spectrum`` (the one-call
Lyapunov spectrum), ``simulate``, ``measures``/``grid``/``cluster``/``sweep``
(parameter grids on dask), ``size_scaling``, ``cost``, ``bifurcation``,
``subsystems_tangent``, ``regrid``. Nothing here prints or knows a
command-line flag; results are :mod:`stchaos.results` types, files are
written through :mod:`stchaos.storage`.
"""
