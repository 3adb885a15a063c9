"""``fpro bench``: every comparison method x pipe x seed, with the paper's tables and figures.

>>> from fpro.bench.runner import BenchSpec, run_bench
>>> run_bench(BenchSpec(scene="simple", methods=("fpro",), pipes=("S-1",), seeds=1,
...                     steps=20_000, out=Path("out/bench")))       # doctest: +SKIP

Modules: ``frenet`` (a Frenet-method policy's episode -> ``MethodResult``, the FPRO rows),
``store`` (result.json), ``runner`` (the resumable loop), ``tables`` (results.csv,
tables.md), ``figures`` (Fig. 6-9 PNGs and the HTML page). This package imports nothing heavy.
"""
