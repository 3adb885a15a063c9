"""Shipped FPRO policies, one per built-in task: ``<scene>/<pipe>.pt`` (see docs/benchmarks.md)."""
