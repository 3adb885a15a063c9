"""CAD in and shop files out (docs/export.md, docs/scene-format.md).

``fpro.cad.read`` tessellates STEP/IGES solids for the scene loader; ``fpro.cad.curve``
turns a pipe's centre line into a B-spline (and back: a CAD centre line into points for
the fitter); ``fpro.cad.lra`` approximates a pipe by straights and constant-radius bends;
``fpro.cad.export`` writes any of them by format. Only ``fpro.cad.occ`` imports the
optional OpenCASCADE binding (``pip install 'fpro[cad]'``).
"""
