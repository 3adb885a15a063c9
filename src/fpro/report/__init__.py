"""Report of a routing run: one self-contained HTML page (plotly) and PNG figures beside it.

>>> from fpro.report import PipeReport, write_report
>>> write_report(out_dir, [PipeReport("Pipe-1", path, program, metrics, "progress.csv")],
...              scene=load_scene("aeroengine"))                     # doctest: +SKIP
PosixPath('.../report.html')

The page shows the scene in 3D with the routed tubes, κ(s) and τ(s) per pipe (Fig. 7-8),
the die axis positions and velocities (Fig. 10a), the metrics table, a layout's pairwise
gaps and, when training logs exist, the learning curves (Fig. 9).
"""

from fpro.report.model import PairGap, PipeReport, Progress, read_progress
from fpro.report.writer import REPORT_FILE, die_axes_file, write_report

__all__ = ["REPORT_FILE", "PairGap", "PipeReport", "Progress", "die_axes_file", "read_progress",
           "write_report"]
