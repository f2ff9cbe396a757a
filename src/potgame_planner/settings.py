"""Solver settings: one documented dataclass, the single source of defaults."""
from __future__ import annotations

from dataclasses import InitVar, dataclass, fields

from potgame_shared import fields as F

from .backends import backend_names, backend_spec

#: The built-in backends, as registered at import (validation asks the registry,
#: :func:`potgame_planner.backends.backend_names`, so later registrations count).
BACKENDS = backend_names()
ALTRO_CODEGEN = ("auto", "background", "off")
#: Choices of ``SolverSettings.altro_riccati``.
ALTRO_RICCATI = ("auto", "unrolled", "loops")
#: Fields that were renamed: old name -> new name (scenario files get a hint).
RENAMED = {"max_cpu_time": "max_wall_time_s"}


def _error(field: str, message: str) -> ValueError:
    return ValueError(f"{field} {message}")


@dataclass
class SolverSettings:
    """Options of the potential OCP solver (all backends).

    Attributes
    ----------
    backend : str
        ``"ipopt"`` (interior point, MUMPS), ``"fatrop"`` (structure-exploiting
        interior point; needs the stage-wise ordering the OCP builder produces)
        or ``"altro"`` (iLQR in an augmented Lagrangian plus an active-set
        projection, :mod:`potgame_planner.altro`); or any other name
        registered with :func:`potgame_planner.backends.register`.
    tol : float
        Solver convergence tolerance (KKT error).
    max_iter : int
        Iteration cap of one solve.
    feasibility_tol : float
        A returned point counts as ``"solved"`` only if its largest violation
        (dynamics, bounds, constraints; metres for distance constraints) is at
        most this.
    max_wall_time_s : float
        Wall-clock cap of one solve in seconds (0 = none).  Backends that
        cannot stop on time (``fatrop``) refuse a positive cap.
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
        ``"background"`` does the same, but when the structure's library
        is not cached yet it compiles in a child process while IPOPT solves,
        and switches to the compiled code once it is ready (a real-time
        planner must not wait for the compiler; see
        :mod:`potgame_planner.altro.build`); ``"off"`` always uses the
        virtual machine.
    altro_cache_dir : str
        ``altro``: cache directory of compiled functions ("" = default, see
        :mod:`potgame_planner.altro.codegen`).
    altro_riccati : str
        ``altro``: how the compiled backward pass runs its Riccati recursion:
        ``"unrolled"`` (all of it generated scalar code: fastest for small
        problems), ``"loops"`` (generated stage expansions, then
        hand-written loops over dense blocks: faster and far quicker to
        compile for large ones, see :mod:`potgame_planner.altro.riccati`) or
        ``"auto"`` (``loops`` from ``LOOPS_FROM_NU`` inputs per stage on).
        The virtual machine always runs ``unrolled``.
    """

    backend: str = "ipopt"
    tol: float = 1e-6
    max_iter: int = 500
    feasibility_tol: float = 1e-5
    max_wall_time_s: float = 0.0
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
    altro_riccati: str = "auto"
    # Old names, accepted only to say what they became (never stored).
    max_cpu_time: InitVar[object] = None

    def __post_init__(self, max_cpu_time=None):
        if max_cpu_time is not None:
            raise ValueError("solver.max_cpu_time was renamed to solver.max_wall_time_s "
                             "(the cap was always wall-clock seconds)")
        self.validate()

    def validate(self) -> None:
        """Check every field; raise ``ValueError`` naming the field (``solver.<name>``)."""
        def name(field):
            return f"solver.{field}"

        F.choice(name("backend"), self.backend, backend_names(), error=_error)
        for field in ("tol", "feasibility_tol", "altro_penalty_init", "altro_constraint_tol",
                      "altro_inner_tol"):
            F.number(name(field), getattr(self, field), above=0, error=_error)
        F.number(name("max_wall_time_s"), self.max_wall_time_s, minimum=0, error=_error)
        F.number(name("init_bow"), self.init_bow, minimum=0, maximum=1, error=_error)
        F.number(name("altro_penalty_scaling"), self.altro_penalty_scaling, above=1,
                 error=_error)
        F.number(name("altro_penalty_max"), self.altro_penalty_max,
                 minimum=self.altro_penalty_init, error=_error)
        for field in ("max_iter", "altro_max_outer"):
            F.integer(name(field), getattr(self, field), minimum=1, error=_error)
        F.integer(name("print_level"), self.print_level, minimum=0, error=_error)
        F.boolean(name("warm_start_duals"), self.warm_start_duals, error=_error)
        F.choice(name("altro_codegen"), self.altro_codegen, ALTRO_CODEGEN, error=_error)
        F.text(name("altro_cache_dir"), self.altro_cache_dir, error=_error)
        F.choice(name("altro_riccati"), self.altro_riccati, ALTRO_RICCATI, error=_error)
        if self.max_wall_time_s > 0 and not backend_spec(self.backend).enforces_wall_time:
            raise _error(name("max_wall_time_s"),
                         f"the {self.backend} backend cannot enforce a wall-time cap "
                         f"(set 0 or pick another backend), got {self.max_wall_time_s:g}")

    @classmethod
    def field_names(cls):
        """Keys a ``solver:`` mapping may have (renamed ones too, to get their message)."""
        return [f.name for f in fields(cls)] + list(RENAMED)
