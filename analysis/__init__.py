"""Estimators and measures on plain arrays (spectra, dimensions, scaling).

Never imports ``stchaos`` or ``solvers``; never prints or opens files.
"""
