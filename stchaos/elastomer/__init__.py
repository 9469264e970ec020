"""The paper's studies of the active elastomer: linear stability, numerical phase diagrams, the figure.

These modules are about one model (:mod:`stchaos.models.systems.elastomer`)
and may say so; generic code never compares a model's name.
"""
