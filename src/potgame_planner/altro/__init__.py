"""ALTRO backend of the potential OCP (``SolverSettings(backend="altro")``).

iLQR on the augmented Lagrangian with the paper's outer loop, then an
active-set projection ("solution polishing"); the per-iteration work runs in
a handful of horizon-wide CasADi functions, compiled to C and cached when a
compiler is present.

Modules: :mod:`.problem` (stage functions of a TrajectoryOCP), :mod:`.ilqr`
(symbolic backward/forward passes and the inner loop), :mod:`.auglag` (outer
loop, the solver), :mod:`.projection` (polishing), :mod:`.codegen` (C code
generation and cache), :mod:`.build` (the build process; with
``altro_codegen: background`` IPOPT solves until it is done).  Measurements: ``potgame bench`` and
``scripts/altro_measure.py``.
"""
from .auglag import AltroSolver, AltroWarmStart, shift_solution

__all__ = ["AltroSolver", "AltroWarmStart", "shift_solution"]
