"""Solver settings: one documented dataclass, the single source of defaults."""
from __future__ import annotations

from dataclasses import dataclass, fields

BACKENDS = ("ipopt", "fatrop")


@dataclass
class SolverSettings:
    """Options of the potential OCP solver (all backends).

    Attributes
    ----------
    backend : str
        ``"ipopt"`` (interior point, MUMPS) or ``"fatrop"`` (structure-exploiting
        interior point; needs the stage-wise ordering the OCP builder produces).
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
    """

    backend: str = "ipopt"
    tol: float = 1e-6
    max_iter: int = 500
    feasibility_tol: float = 1e-5
    max_cpu_time: float = 0.0
    print_level: int = 0
    init_bow: float = 0.1
    warm_start_duals: bool = False

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        if self.backend not in BACKENDS:
            raise ValueError(f"solver.backend must be one of {', '.join(BACKENDS)}, "
                             f"got {self.backend!r}")
        for name in ("tol", "feasibility_tol"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not v > 0:
                raise ValueError(f"solver.{name} must be a positive number, got {v!r}")
        if not isinstance(self.max_iter, int) or isinstance(self.max_iter, bool) \
                or self.max_iter < 1:
            raise ValueError(f"solver.max_iter must be a positive integer, got {self.max_iter!r}")
        if not isinstance(self.max_cpu_time, (int, float)) or self.max_cpu_time < 0:
            raise ValueError(f"solver.max_cpu_time must be >= 0, got {self.max_cpu_time!r}")
        if not isinstance(self.print_level, int) or self.print_level < 0:
            raise ValueError(f"solver.print_level must be a non-negative integer")
        if not isinstance(self.init_bow, (int, float)) or not 0 <= self.init_bow <= 1:
            raise ValueError(f"solver.init_bow must be in [0, 1], got {self.init_bow!r}")

    @classmethod
    def field_names(cls):
        return [f.name for f in fields(cls)]
