"""Manufactured-pipe validation (Section 4.4, Table 4, Fig. 12) and scan simulation.

- :mod:`fpro.validate.scan`: simulated scans (springback, transitions, noise, density,
  occlusion, outliers, scanner frame).
- :mod:`fpro.validate.cloud`: reading and writing scan clouds.
- :mod:`fpro.validate.axis`: central axis by the iterative detection-sphere method.
- :mod:`fpro.validate.springback`: springback factors and the die correction K.
- :mod:`fpro.validate.register`: rigid registration of the axis to the design.
- :mod:`fpro.validate.metrics`: LCSS, discrete Fréchet, DTW, EDR.
- :mod:`fpro.validate.pipeline`: the whole validation, computed without writing.
- :mod:`fpro.validate.report`: Table 4 text, metrics.json, axis.csv, figures.

See docs/validation.md.
"""
