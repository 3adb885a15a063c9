"""Pipe geometry: Hermite curvature/torsion profiles and Frenet-Serret reconstruction.

Modules: ``hermite`` (Eq. 17-18), ``frenet`` (Eq. 12-13, batched Magnus/RK4 kernels,
Eq. 23 frame rotation), ``path`` (``PipePath`` and the path file), ``mesh`` (tube surface).
Import from the modules; this package imports nothing heavy.
"""
