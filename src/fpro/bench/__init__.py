"""``fpro bench``: every comparison method x pipe x seed, with the paper's tables and figures.

>>> from fpro.bench.runner import BenchSpec, run_bench
>>> run_bench(BenchSpec(scene="simple", methods=("fpro",), pipes=("S-1",), seeds=1,
...                     steps=20_000, out=Path("out/bench")))       # doctest: +SKIP

Modules: ``runner`` (the resumable loop), ``ray_runner`` (its runs as Ray tasks),
``claims`` (one process per run, however many share the store), ``store`` (result.json),
``collect`` (stores of several machines merged), ``tables`` (results.csv, tables.md),
``verdicts`` (held / not held for each of the paper's comparison claims),
``figures`` (Fig. 6-9 PNGs and the HTML page), ``paper`` (the paper's reported numbers).
The methods themselves are in ``fpro.methods``. This package imports nothing heavy.
"""
