"""The free-bending machine side (Section 2): die mapping, manufacturability, programs.

* :mod:`fpro.manufacturing.freebend`: ``die_trajectory(s, kappa, tau, params)`` (Eq. 7-10).
* :mod:`fpro.manufacturing.feasible`: the allowed node values (κ, τ), Eq. (11), (19)-(20).
* :mod:`fpro.manufacturing.constraints`: the die bound, continuity, MVR, the report.
* :mod:`fpro.manufacturing.program`: ``build_program(path, params, limits)`` and export.
* :mod:`fpro.manufacturing.params`: ``MachineParams``, ``BendLimits``.
"""
