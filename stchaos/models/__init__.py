"""Models: the built-in systems (one module each), the scenes (TOML), the numerics table, run targets.

A model fact (its field and state names, grid, boundary condition, a stable
step estimate, the schemes its kernels allow) lives in its
:class:`~stchaos.models.systems.base.SystemSpec`, never as a test of its name
in generic code.
"""
