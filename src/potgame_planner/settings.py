"""Solver settings: one documented dataclass, the single source of defaults."""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

BACKENDS = ("ipopt", "fatrop", "altro")
ALTRO_CODEGEN = ("auto", "off")


@dataclass
class SolverSettings:
    """Options of the potential OCP solver (all backends).

    Attributes
    ----------
    backend : str
        ``"ipopt"`` (interior point, MUMPS), ``"fatrop"`` (structure-exploiting
        interior point; needs the stage-wise ordering the OCP builder produces)
        or ``"altro"`` (iLQR in an augmented Lagrangian plus an active-set
        projection, :mod:`potgame_planner.altro`).
    tol : float
        Solver convergence tolerance (KKT error).
    max_iter : int
        Iteration cap of one solve.
    feasibility_tol : float
        A returned point counts as ``"solved"`` only if its largest violation
        (dynamics, bounds, constraints; metres for distance constraints) is at
        most this.
    max_cpu_time : float
        Wall-clock cap of one solve in seconds (0 = none).
    print_level : int
        Solver verbosity (0 = silent).
    init_bow : float
        Lateral bow of the default initial guess, as a fraction of each
        agent's start-goal distance; breaks the symmetry of straight-line
        guesses that would send several agents through one point.
    warm_start_duals : bool
        Also warm-start the multipliers (IPOPT ``warm_start_init_point``).
        ``altro`` always reuses a warm start's multipliers and penalties.
    altro_penalty_init : float
        ``altro``: initial penalty ``mu`` of every constraint row (crowded
        scenes, e.g. 16 agents swapping through one point, converge in far
        fewer iterations with 1e3).
    altro_penalty_scaling : float
        ``altro``: penalty growth ``phi > 1`` per outer iteration, applied to
        the rows whose violation did not shrink to a quarter.
    altro_penalty_max : float
        ``altro``: penalty cap.
    altro_max_outer : int
        ``altro``: augmented-Lagrangian outer iterations at most.
    altro_constraint_tol : float
        ``altro``: the AL loop hands over to the active-set projection once
        the largest violation (and ``min(-g, lam/mu)`` of every inequality
        with a positive multiplier) is below this; the projection then
        drives the violation to ``1e-3 * feasibility_tol``.  ``tol`` is the
        inner iLQR stopping tolerance (predicted decrease relative to
        ``1 + |merit|``) once the violation is within ten times this.
    altro_inner_tol : float
        ``altro``: looser inner tolerance while far from feasible.
    altro_codegen : str
        ``altro``: ``"auto"`` compiles the solver functions to C (cached on
        disk) when a C compiler exists, else uses CasADi's virtual machine;
        ``"off"`` always uses the virtual machine.
    altro_cache_dir : str
        ``altro``: cache directory of compiled functions ("" = default, see
        :mod:`potgame_planner.altro.codegen`).
    """

    backend: str = "ipopt"
    tol: float = 1e-6
    max_iter: int = 500
    feasibility_tol: float = 1e-5
    max_cpu_time: float = 0.0
    print_level: int = 0
    init_bow: float = 0.1
    warm_start_duals: bool = False
    altro_penalty_init: float = 100.0
    altro_penalty_scaling: float = 5.0
    altro_penalty_max: float = 1e8
    altro_max_outer: int = 20
    altro_constraint_tol: float = 1e-3
    altro_inner_tol: float = 1e-5
    altro_codegen: str = "auto"
    altro_cache_dir: str = ""

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        if self.backend not in BACKENDS:
            raise ValueError(f"solver.backend must be one of {', '.join(BACKENDS)}, "
                             f"got {self.backend!r}")
        def real(name):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"solver.{name} must be a finite number, got {v!r}")
            return v

        def integer(name):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int):
                raise ValueError(f"solver.{name} must be an integer, got {v!r}")
            return v

        for name in ("tol", "feasibility_tol"):
            if not real(name) > 0:
                raise ValueError(f"solver.{name} must be positive, got {getattr(self, name)!r}")
        if integer("max_iter") < 1:
            raise ValueError(f"solver.max_iter must be a positive integer, got {self.max_iter!r}")
        if real("max_cpu_time") < 0:
            raise ValueError(f"solver.max_cpu_time must be >= 0, got {self.max_cpu_time!r}")
        if integer("print_level") < 0:
            raise ValueError(f"solver.print_level must be a non-negative integer, "
                             f"got {self.print_level!r}")
        if not 0 <= real("init_bow") <= 1:
            raise ValueError(f"solver.init_bow must be in [0, 1], got {self.init_bow!r}")
        if not isinstance(self.warm_start_duals, bool):
            raise ValueError(f"solver.warm_start_duals must be true or false, "
                             f"got {self.warm_start_duals!r}")
        self._validate_altro()

    def _validate_altro(self) -> None:
        def number(name, ok, what):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not ok(v):
                raise ValueError(f"solver.{name} must be {what}, got {v!r}")
        number("altro_penalty_init", lambda v: v > 0, "a positive number")
        number("altro_penalty_scaling", lambda v: v > 1, "a number > 1")
        number("altro_penalty_max", lambda v: v >= self.altro_penalty_init,
               "a number >= altro_penalty_init")
        number("altro_constraint_tol", lambda v: v > 0, "a positive number")
        number("altro_inner_tol", lambda v: v > 0, "a positive number")
        v = self.altro_max_outer
        if not isinstance(v, int) or isinstance(v, bool) or v < 1:
            raise ValueError(f"solver.altro_max_outer must be a positive integer, got {v!r}")
        if self.altro_codegen not in ALTRO_CODEGEN:
            raise ValueError(f"solver.altro_codegen must be one of {', '.join(ALTRO_CODEGEN)}, "
                             f"got {self.altro_codegen!r}")
        if not isinstance(self.altro_cache_dir, str):
            raise ValueError(f"solver.altro_cache_dir must be a string (a directory), "
                             f"got {self.altro_cache_dir!r}")

    @classmethod
    def field_names(cls):
        return [f.name for f in fields(cls)]
