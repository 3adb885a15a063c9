"""fpro: Frenet-based pipe routing optimisation (FPRO) for free-bent aeroengine pipes."""

__version__ = "0.1.0"
