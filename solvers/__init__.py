"""Numerics on plain arrays: stencils, steppers with exact tangents, the QR engine.

Never imports ``stchaos`` or ``analysis``; never prints or opens files.

The one exception: :mod:`analysis.correlated` (statistics of correlated
samples: batch means, blocking analysis), a leaf that imports only NumPy and
``math``. The QR engine takes its error bars from it so that the engine and
the estimators in :mod:`analysis` share one implementation.
"""
