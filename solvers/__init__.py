"""Numerics on plain arrays: stencils, steppers with exact tangents, the QR engine.

Never imports ``stchaos`` or ``analysis``; never prints or opens files.
"""
