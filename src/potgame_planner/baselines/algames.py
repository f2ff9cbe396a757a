"""ALGAMES: augmented-Lagrangian Newton solver for constrained dynamic games.

Written from the published algorithm (Le Cleac'h, Schwager, Manchester,
"ALGAMES: a fast augmented Lagrangian solver for constrained dynamic games",
RSS 2020 / Autonomous Robots 2022); it does not use the potential structure
and solves any open-loop game of this library's form.

Problem
-------
Joint states ``X = (x_1, ..., x_T)`` (n each), joint inputs
``U = (u_0, ..., u_{T-1})`` (m each; player ``i`` owns the rows ``U^i``),
dynamics residual ``D_k = x_{k+1} - f(x_k, u_k)`` (``x_0`` given) and the
constraints ``C(X, U)`` (every constraint of the game, the input and state
boxes included; ``c <= 0`` and ``h = 0``).  Player ``i``'s augmented
Lagrangian is::

    L_i = J_i(X, U) + mu_i' D(X, U) + lam' C + 1/2 C' I_rho C

with its **own** dynamics multipliers ``mu_i`` (n x T) and the **common**
constraint multipliers ``lam`` and penalty ``rho`` (``I_rho`` = ``rho`` on
equalities and on inequalities with ``c >= 0`` or ``lam > 0``, else 0).
The first-order conditions of all players form one square system::

    G(y) = [grad_{X, U^1} L_1; ...; grad_{X, U^N} L_N; D] = 0,
    y = (X, U, mu_1, ..., mu_N)

Inner loop: Newton's method on ``G`` with a regularised Jacobian (``+delta``
on each player's own primal block, i.e. a proximal term; ``delta`` grows when
the line search fails) and a backtracking line search on ``||G||_1``.
Outer loop: dual ascent ``lam <- max(0, lam + rho c)`` (``lam + rho h`` for
equalities) and penalty increase ``rho <- 10 rho`` up to ``rho_max``.
``G`` and its Jacobian are built symbolically once (CasADi SX) with ``x0``,
the goals, ``rho`` (one per constraint), ``lam`` and ``delta`` as
parameters; unknowns and equations are ordered stage by stage so that the
sparse LU (CasADi's CSparse plugin) has almost no fill-in, and one call of a
compiled function evaluates ``G``, its Jacobian and the Newton step.

Where this implementation departs from the published defaults (each choice
measured on the four-unicycle benchmark, see docs/benchmarks.md):

* input box bounds implied by a ``max_speed`` row are left out (same
  feasible set; otherwise both are active at ``u = (s, 0, 0)`` and their
  shared multiplier converges at a crawl -- the rod game went from 8/50 to
  50/50);
* distance constraints enter in norm form ``d - |r|`` (same feasible set as
  the library's squared form, whose gradient vanishes when two agents
  coincide -- a stationary point Newton's method converged to);
* distance constraints start at ``rho0_distance = 100`` (other constraints at
  ``rho0 = 1``): with ``rho0 = 1`` the first subproblem lets agents pass
  through each other and the penalty path ends in jams;
* a constraint's penalty grows only while its violation did not shrink by
  ``rho_decrease`` (``rho_update = "lagging"``; ``"always"`` is the published
  schedule);
* the initial guess is the bowed straight line with bow 0.25 (the potential
  OCP uses 0.1);
* an inner loop whose line search fails ``max_stalls`` times hands over to
  the outer update instead of spending its remaining iterations;
* the penalty is capped at ``rho_max = 1e4`` (published 1e7) with up to 30
  outer and 40 Newton iterations per outer iteration: near-feasible runs
  stalled at rho = 1e7, where ``rho c grad c`` dominates ``G`` and the Newton
  system is too ill-conditioned for the line search; with the lower cap the
  multiplier updates finish the job (the augmented Lagrangian converges at a
  bounded penalty);
* a first continuation stage with every keep-out radius inflated by 25 %
  (``distance_homotopy``, 3 outer iterations), warm-starting the real
  problem, and, if a solve does not end ``"solved"``, restarts from guesses
  bowed 0.1 and 0.4 (``restart_bows``).  Both only change the starting point
  of the same ALGAMES iteration on the same game; the potential OCP is not
  used.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Dict, Mapping, Tuple

import casadi as ca
import numpy as np

from ..constraints import (INPUT, STATE, CylinderClearance, CylinderObstacle, MinDistance,
                           SphereObstacle, max_speed_caps)
from ..game import Game
from ..initial_guess import straight_bowed_guess
from ..potential import build_potential
from ..solution import Solution, evaluate_costs, min_distances
from . import JointResiduals, split_trajectories, stack_trajectories


@dataclass
class AlgamesSettings:
    """Options of :class:`AlgamesSolver` (see the module docstring for the choices).

    Attributes
    ----------
    rho0 : float
        Initial penalty of every constraint but the distance constraints
        (input/state bounds, equalities, ...); published: 1.
    rho0_distance : float
        Initial penalty of keep-out/min-distance constraints.
    rho_growth, rho_max : float
        Penalty factor per outer iteration and cap (published: 10, 1e7;
        default cap 1e4, see the module docstring).
    rho_update : str
        ``"always"`` (every constraint, every outer iteration) or
        ``"lagging"`` (only constraints whose violation did not drop below
        ``rho_decrease`` times the previous one).
    rho_decrease : float
        See ``rho_update``.
    max_outer : int
        Outer (multiplier/penalty) iterations of the full problem (published: ~20).
    max_inner : int
        Newton iterations per outer iteration (published: ~20).
    inner_tol : float
        An outer iteration's Newton loop stops at ``||G||_inf <= inner_tol``.
    tol : float
        Converged when ``||G||_inf <= tol`` (stationarity of every player's
        augmented Lagrangian and the dynamics) ...
    constraint_tol : float
        ... and the largest constraint violation is at most this (m for
        distance constraints).
    feasibility_tol : float
        The returned :class:`Solution` is ``"solved"`` only if converged and
        its largest violation (dynamics, constraints, bounds) is at most this.
    regularization : float
        Smallest ``delta`` on each player's own primal Jacobian block.
    max_backtracks : int
        Step halvings in the line search; without a decrease of ``||G||``
        ``delta`` is multiplied by 100 and the step recomputed.
    max_stalls : int
        Failed line searches after which an inner loop ends.
    merit_norm : int
        Norm of the line-search merit ``||G||`` (1 or 2).
    linear_solver : str
        CasADi ``Linsol`` plugin for the sparse Newton system.
    distance_form : str
        ``"norm"`` or ``"squared"`` (the library's own form) for distance
        constraints.
    penalty_form : str
        ``"published"`` (``lam' c + 1/2 c' I_rho c``) or ``"phr"``
        (Powell-Hestenes-Rockafellar).
    norm_smoothing : float
        ``eps`` (m) of the norm form ``sqrt(R^2+eps^2) - sqrt(|r|^2+eps^2)``.
    init_bow : float
        Bow of the default straight-line initial guess (fraction of the
        start-goal distance).
    max_time : float
        Wall-clock cap of one solve in seconds (0 = none).
    complementarity_tol : float
        Converged also requires, on every slack inequality with ``lam > 0``,
        ``min(|lam + rho c|, -c)`` at most this (a stationary point of a
        stage with stale multipliers is not an equilibrium).
    distance_homotopy : tuple of float
        Continuation on the keep-out distances (norm form only): factors
        ``s`` in [0, 2] of every radius, solved in turn before the full
        problem (``s = 1``), each stage warm-starting the primal, the
        multipliers and the penalties of the next.  Default ``(1.25,)``: a
        first, inflated-radius stage; ``()`` disables it.  Shrinking from
        below (``(0.0, 0.5)``) was worse (agents tunnel through each other).
    homotopy_outer : int
        Outer iterations of each continuation stage (default 3).
    restart_bows : tuple of float
        Bows of fresh initial guesses tried, in turn, when a solve does not
        end ``"solved"``; the first solved result is returned (else the
        first attempt's); ``solve_time_s`` covers all attempts.  Default
        ``(0.1, 0.4)``; ``()`` disables restarts.
    """

    rho0: float = 1.0
    rho0_distance: float = 100.0
    rho_growth: float = 10.0
    rho_max: float = 1e4
    rho_update: str = "lagging"
    rho_decrease: float = 0.25
    max_outer: int = 30
    max_inner: int = 40
    inner_tol: float = 1e-6
    tol: float = 1e-6
    constraint_tol: float = 1e-6
    feasibility_tol: float = 1e-5
    regularization: float = 1e-8
    max_backtracks: int = 12
    max_stalls: int = 3
    merit_norm: int = 1
    linear_solver: str = "csparse"
    distance_form: str = "norm"
    penalty_form: str = "published"
    norm_smoothing: float = 1e-3
    init_bow: float = 0.25
    max_time: float = 0.0
    complementarity_tol: float = 1e-4
    distance_homotopy: tuple = (1.25,)
    homotopy_outer: int = 3
    restart_bows: tuple = (0.1, 0.4)

    def validate(self) -> None:
        for name in ("rho0", "rho0_distance", "rho_max", "inner_tol", "tol", "constraint_tol",
                     "feasibility_tol", "norm_smoothing", "complementarity_tol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and v > 0):
                raise ValueError(f"algames.{name} must be a positive number, got {v!r}")
        if not self.rho_growth >= 1:
            raise ValueError(f"algames.rho_growth must be >= 1, got {self.rho_growth!r}")
        self.distance_homotopy = tuple(float(v) for v in self.distance_homotopy)
        self.restart_bows = tuple(float(v) for v in self.restart_bows)
        if any(not 0 <= v <= 1 for v in self.restart_bows) or any(
                not 0 <= v <= 2 for v in self.distance_homotopy):
            raise ValueError("algames.restart_bows must lie in [0, 1], "
                             "algames.distance_homotopy in [0, 2]")
        for name in ("max_outer", "max_inner", "max_backtracks", "max_stalls", "homotopy_outer"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ValueError(f"algames.{name} must be a positive integer, got {v!r}")
        if self.regularization < 0 or self.max_time < 0:
            raise ValueError("algames.regularization and algames.max_time must be >= 0")
        if not 0 < self.rho_decrease < 1:
            raise ValueError(f"algames.rho_decrease must be in (0, 1), got {self.rho_decrease!r}")
        if self.rho_update not in ("always", "lagging"):
            raise ValueError(f"algames.rho_update must be 'always' or 'lagging', "
                             f"got {self.rho_update!r}")
        if self.penalty_form not in ("published", "phr"):
            raise ValueError(f"algames.penalty_form must be 'published' or 'phr', "
                             f"got {self.penalty_form!r}")
        if self.merit_norm not in (1, 2):
            raise ValueError(f"algames.merit_norm must be 1 or 2, got {self.merit_norm!r}")
        if not 0 <= self.init_bow <= 1:
            raise ValueError(f"algames.init_bow must be in [0, 1], got {self.init_bow!r}")
        if self.distance_form not in ("norm", "squared"):
            raise ValueError(f"algames.distance_form must be 'norm' or 'squared', "
                             f"got {self.distance_form!r}")
        if not ca.has_linsol(self.linear_solver):
            raise ValueError(f"algames.linear_solver {self.linear_solver!r} is not available")


def _radius(c):
    """The radius ``R`` of a keep-out constraint written ``(R^2 - |r|^2) / (2R) <= 0``."""
    if isinstance(c, MinDistance):
        return c.min_distance
    if isinstance(c, (CylinderClearance, SphereObstacle, CylinderObstacle)):
        return c.radius
    return None


def _norm_form(c, R, eps, scale=1.0):
    """``sqrt(R^2 + eps^2) - sqrt(|r|^2 + eps^2)`` from the squared form ``c``.

    ``|r|^2 = R^2 - 2 R c``; the map ``c -> result`` is strictly increasing
    with the same zero, so the feasible set is exactly the same.  Unlike the
    squared form, whose gradient vanishes when the two bodies coincide (a
    stationary point that Newton's method on ``G`` converges to), its
    gradient has unit length except within ``eps`` of coincidence.
    """
    Rs = scale * R
    return ca.sqrt(Rs * Rs + eps * eps) - ca.sqrt(ca.fmax(R * R - 2 * R * c, 0) + eps * eps)


class AlgamesSolver:
    """ALGAMES for a :class:`Game`; build once, solve from many initial states.

    Parameters
    ----------
    game : Game
    settings : AlgamesSettings, optional

    Attributes
    ----------
    sizes : dict
        ``states`` (n T), ``inputs`` (m T), ``multipliers`` (N n T),
        ``unknowns``, ``constraints`` and ``jacobian_nnz``.
    build_time_s : float
        Symbolic construction time (s).
    last_stats : dict
        Diagnostics of the last :meth:`solve` (outer/inner iterations, final
        ``rho``, ``||G||_inf``, constraint violation, history).
    """

    def __init__(self, game: Game, settings: AlgamesSettings | None = None):
        self.game = game
        self.settings = settings if settings is not None else AlgamesSettings()
        self.settings.validate()
        self.potential = build_potential(game, check=False)   # no potential shortcut
        self.residuals = JointResiduals(game)
        self.last_stats: Dict[str, object] = {}
        t0 = time.perf_counter()
        self._build()
        self.build_time_s = time.perf_counter() - t0

    # ---------------------------------------------------------------- build
    def _constraints(self, Xf, U, scale=1.0):
        """Every constraint of the game (bounds included).

        Returns
        -------
        C : SX (nc, 1)
        eq : ndarray (nc,) of bool
            Equality rows.
        dist : ndarray (nc,) of bool
            Rows of distance (keep-out) constraints.
        """
        game, T = self.game, self.game.horizon
        rows, eq, dist = [], [], []

        def add(expr, is_eq, is_dist=False):
            expr = ca.vec(expr)
            rows.append(expr)
            eq.extend([is_eq] * expr.numel())
            dist.extend([is_dist] * expr.numel())

        for c in game.constraints:
            steps = range(1, T + 1) if c.stage == STATE else range(T)
            R = _radius(c)
            for k in steps:
                e = c.expr(game.split_state(Xf[:, k]),
                           game.split_input(U[:, k]) if c.stage == INPUT else None)
                if R is not None and self.settings.distance_form == "norm":
                    e = _norm_form(e, R, self.settings.norm_smoothing, scale)
                add(e, c.equality, R is not None)
        xlo = np.concatenate([a.state_bounds()[0] for a in game.agents])
        xhi = np.concatenate([a.state_bounds()[1] for a in game.agents])
        ulo = np.concatenate([a.input_bounds()[0] for a in game.agents])
        uhi = np.concatenate([a.input_bounds()[1] for a in game.agents])
        # Box bounds implied by a max_speed row get no row (see max_speed_caps;
        # rod game: the violation had shrunk 2 % per outer iteration).
        cap = max_speed_caps(game.constraints, game.agents)
        implied_hi, implied_lo = uhi >= cap, ulo <= -cap
        for lo, hi, V, skip_lo, skip_hi in ((ulo, uhi, U, implied_lo, implied_hi),
                                            (xlo, xhi, Xf[:, 1:], None, None)):
            for r in range(lo.size):
                if np.isfinite(hi[r]) and not (skip_hi is not None and skip_hi[r]):
                    add(V[r, :] - hi[r], False)
                if np.isfinite(lo[r]) and not (skip_lo is not None and skip_lo[r]):
                    add(lo[r] - V[r, :], False)
        C = ca.vertcat(*rows) if rows else ca.SX.zeros(0, 1)
        return C, np.asarray(eq, dtype=bool), np.asarray(dist, dtype=bool)

    def _build(self):
        game, T, s = self.game, self.game.horizon, self.settings
        n, m, N = game.state_dim, game.input_dim, len(game.agents)
        x0 = ca.SX.sym("x0", n)
        goal = ca.SX.sym("goal", n)
        X = ca.SX.sym("X", n, T)
        U = ca.SX.sym("U", m, T)
        M = [ca.SX.sym(f"mu_{a.name}", n, T) for a in game.agents]
        Xf = ca.horzcat(x0, X)
        D = ca.vec(X - game.joint_step().map(T)(Xf[:, :T], U))
        dscale = ca.SX.sym("dscale")        # continuation factor on keep-out radii
        C, eq, dist = self._constraints(Xf, U, dscale)
        nc = C.numel()
        lam = ca.SX.sym("lam", nc)
        rho = ca.SX.sym("rho", nc)          # one penalty per constraint (diagonal I_rho)
        delta = ca.SX.sym("delta")
        self._eq, self._dist = eq, dist
        if nc:
            eqm = ca.DM(eq.astype(float))
            if s.penalty_form == "published":
                # I_rho: rho on equalities and on inequalities that are violated
                # or have a positive multiplier, 0 otherwise.
                active = ca.fmax(eqm, ca.if_else(ca.logic_or(C >= 0, lam > 0), 1, 0))
                A = ca.dot(lam, C) + 0.5 * ca.dot(rho * active, C * C)
            else:   # Powell-Hestenes-Rockafellar: sum (max(0, lam + rho c)^2 - lam^2) / (2 rho)
                shifted = lam + rho * C
                shifted = eqm * shifted + (1 - eqm) * ca.fmax(shifted, 0)
                A = ca.sum1((shifted * shifted - lam * lam) / (2 * rho))
        else:
            A = ca.SX(0)
        z = ca.vertcat(ca.vec(X), ca.vec(U))
        grad_A = ca.gradient(A, z)
        G_parts, row_blocks = [], []
        islices = game.input_slices()
        G_rows = 0
        y_u0 = n * T
        for i, a in enumerate(game.agents):
            Xg = ca.repmat(goal, 1, T)
            J = ca.sum2(self.potential.agent_running[a.name].map(T)(Xf[:, :T], U, Xg)) \
                + self.potential.agent_terminal[a.name](Xf[:, T], goal)
            grad = ca.gradient(J, z) + ca.jtimes(D, z, ca.vec(M[i]), True) + grad_A
            sl = islices[a.name]
            own_u = np.array([y_u0 + k * m + r for k in range(T) for r in range(sl.start, sl.stop)])
            sel = np.concatenate([np.arange(n * T), own_u])
            G_parts.append(grad[sel.tolist()])
            row_blocks.append((G_rows, sl.stop - sl.start))
            G_rows += sel.size
        G = ca.vertcat(*G_parts, D)
        y = ca.vertcat(z, *[ca.vec(Mi) for Mi in M])
        ny = y.numel()
        assert G.numel() == ny, (G.numel(), ny)
        # Stage-wise ordering of unknowns and equations: the Jacobian becomes
        # block-banded and sparse LU has almost no fill-in (the natural
        # order costs ~200x more per factorization).
        rows, cols = self._stage_order(row_blocks)
        G, y = G[rows.tolist()], y[cols.tolist()]
        inv = np.empty(ny, dtype=int)
        inv[cols] = np.arange(ny)
        self._to_stage = cols          # y_stage = y_natural[cols]
        self._from_stage = inv         # y_natural = y_stage[inv]
        p = ca.vertcat(x0, goal, rho, lam, dscale, delta)
        Jac = ca.jacobian(G, y)
        Jac = Jac + delta * self._regularizer(rows, cols, row_blocks)
        self._G = ca.Function("algames_G", [y, p], [G])
        self._C = ca.Function("algames_C", [y, p], [C])
        GJ = ca.Function("algames_GJ", [y, p], [G, Jac])
        # Newton step: one call evaluates G, its Jacobian and solves the system.
        ym, pm = ca.MX.sym("y", ny), ca.MX.sym("p", p.numel())
        Gm, Jm = GJ(ym, pm)
        step = ca.solve(Jm, -Gm, s.linear_solver)
        self._step = ca.Function("algames_step", [ym, pm], [Gm, step])
        self.sizes = {"players": N, "states": n * T, "inputs": m * T,
                      "multipliers": N * n * T, "unknowns": ny, "constraints": nc,
                      "jacobian_nnz": int(Jac.nnz())}
        self._ny, self._nc, self._nz = ny, nc, n * T + m * T

    def _stage_order(self, row_blocks):
        """Permutations (natural -> stage-wise) of the equations and unknowns.

        Natural order: ``y = (vec X, vec U, vec mu_1, ..., vec mu_N)`` and
        ``G = (G_1, ..., G_N, vec D)`` with ``G_i = (grad_X L_i, grad_{U^i} L_i)``.
        Stage ``k`` (0..T-1) groups the unknowns ``(u_k, mu_1,k, ..., mu_N,k,
        x_{k+1})`` and the equations ``(grad_{u^i_k} L_i for all i,
        grad_{x_{k+1}} L_i for all i, D_k)``.

        Returns
        -------
        rows, cols : ndarray (ny,) of int
            ``G_stage = G_natural[rows]``, ``y_stage = y_natural[cols]``.
        """
        n, m, T = self.game.state_dim, self.game.input_dim, self.game.horizon
        N = len(self.game.agents)
        d_off = row_blocks[-1][0] + n * T + row_blocks[-1][1] * T
        rows, cols = [], []
        for k in range(T):
            cols += [n * T + k * m + r for r in range(m)]
            for v in range(N):
                cols += [n * T + m * T + v * n * T + k * n + r for r in range(n)]
            cols += [k * n + r for r in range(n)]
            for off, mi in row_blocks:
                rows += [off + n * T + k * mi + r for r in range(mi)]
            for off, _ in row_blocks:
                rows += [off + k * n + r for r in range(n)]
            rows += [d_off + k * n + r for r in range(n)]
        rows, cols = np.asarray(rows), np.asarray(cols)
        ny = rows.size
        if not (np.array_equal(np.sort(rows), np.arange(ny))
                and np.array_equal(np.sort(cols), np.arange(ny))):
            raise AssertionError("stage ordering is not a permutation")
        return rows, cols

    def _regularizer(self, rows, cols, row_blocks):
        """Sparse 0/1 matrix (stage order): player i's rows x its own primal unknowns.

        Adding ``delta`` times it to the Jacobian is Newton's method on every
        player's Lagrangian plus the proximal term ``delta/2 |(X, U^i) - .|^2``.
        """
        n, m, T = self.game.state_dim, self.game.input_dim, self.game.horizon
        ny = rows.size
        row_pos = np.empty(ny, dtype=int)
        row_pos[rows] = np.arange(ny)
        col_pos = np.empty(ny, dtype=int)
        col_pos[cols] = np.arange(ny)
        r_idx, c_idx = [], []
        islices = self.game.input_slices()
        for (off, mi), a in zip(row_blocks, self.game.agents):
            sl = islices[a.name]
            own = [n * T + k * m + r for k in range(T) for r in range(sl.start, sl.stop)]
            nat_cols = list(range(n * T)) + own
            r_idx += [row_pos[off + j] for j in range(len(nat_cols))]
            c_idx += [col_pos[c] for c in nat_cols]
        return ca.DM(ca.Sparsity.triplet(ny, ny, r_idx, c_idx), 1.0)

    # ------------------------------------------------------------- numerics
    def _pack(self, states, inputs) -> np.ndarray:
        X, U = stack_trajectories(self.game, states, inputs)
        y = np.zeros(self._ny)
        y[:self._nz] = np.concatenate([X[:, 1:].ravel(order="F"), U.ravel(order="F")])
        return y[self._to_stage]

    def _unpack(self, y, x0_joint):
        n, m, T = self.game.state_dim, self.game.input_dim, self.game.horizon
        y = y[self._from_stage]
        X = np.hstack([x0_joint[:, None], y[:n * T].reshape(n, T, order="F")])
        U = y[n * T:self._nz].reshape(m, T, order="F")
        return split_trajectories(self.game, X, U)

    def _violation(self, c) -> float:
        if c.size == 0:
            return 0.0
        if not np.all(np.isfinite(c)):
            return float("inf")      # Python's max() would drop a NaN here
        return float(max(np.max(np.maximum(c[~self._eq], 0.0), initial=0.0),
                         np.max(np.abs(c[self._eq]), initial=0.0)))

    def solve(self, x0: Mapping[str, np.ndarray], goals: Mapping[str, np.ndarray],
              initial: Tuple[Mapping, Mapping] | None = None) -> Solution:
        """Find a generalized Nash equilibrium from ``x0`` toward ``goals``.

        Parameters
        ----------
        x0, goals : mapping name -> ndarray (n_i,)
        initial : (states, inputs), optional
            Initial guess per agent, arrays (T+1, n_i) and (T, m_i); default
            the bowed straight-line guess.  Multipliers start at zero.

        Returns
        -------
        Solution
            ``backend == "algames"``; ``iterations`` counts Newton steps;
            ``status`` is ``"solved"`` (converged and feasible),
            ``"infeasible"``, ``"max_outer"``, ``"diverged"`` or ``"timeout"``.
            Outer iterations and residuals are in :attr:`last_stats`, with
            ``attempts`` (1 + the restarts made).
        """
        s, game = self.settings, self.game
        t0 = time.perf_counter()
        if initial is None:
            initial = straight_bowed_guess(game, x0, goals, s.init_bow)
        sol = self._solve_from(x0, goals, initial, t0)
        first, first_stats = sol, self.last_stats
        attempts = 1
        for bow in s.restart_bows:
            if sol.status == "solved":
                break
            if s.max_time and time.perf_counter() - t0 > s.max_time:
                break
            sol = self._solve_from(x0, goals, straight_bowed_guess(game, x0, goals, bow), t0)
            attempts += 1
        if sol.status != "solved":
            sol, self.last_stats = first, first_stats
        self.last_stats["attempts"] = attempts
        sol.solve_time_s = time.perf_counter() - t0
        return sol

    def _solve_from(self, x0, goals, initial, t0) -> Solution:
        """One solve (continuation stages, then the full problem) from ``initial``."""
        s, game = self.settings, self.game
        x0j, gj = game.stack(x0), game.stack(goals)
        y = self._pack(*initial)
        lam = np.zeros(self._nc)
        rho = np.where(self._dist, s.rho0_distance, s.rho0).astype(float)
        newton, outer, stalls, converged, reason = 0, 0, 0, False, "max_outer"
        history = []
        g_inf = viol = np.inf
        stages = [(float(v), s.homotopy_outer) for v in s.distance_homotopy] + [(1.0, s.max_outer)]
        for scale, max_outer in stages:
            prev_c = np.full(self._nc, np.inf)
            converged, reason = False, "max_outer"
            for outer in range(1, max_outer + 1):
                p = np.concatenate([x0j, gj, rho, lam, [scale, 0.0]])
                y, steps, g_inf, stalled = self._newton(y, p, t0)
                newton += steps
                stalls += stalled
                c = np.asarray(self._C(y, p)).ravel()
                viol = self._violation(c)
                # complementarity of the effective multiplier lam + rho c of a
                # slack inequality with lam > 0 (a continuation stage's
                # multipliers may be stale for the next one)
                ineq = (~self._eq) & (c < 0) & (lam > 0)
                comp = float(np.max(np.minimum(np.abs(lam[ineq] + rho[ineq] * c[ineq]),
                                               -c[ineq]), initial=0.0))
                history.append({"outer": outer, "scale": scale, "complementarity": comp,
                                "rho_max": float(rho.max(initial=0.0)),
                                "newton": newton, "G_inf": g_inf, "violation": viol})
                if g_inf <= s.tol and viol <= s.constraint_tol and comp <= s.complementarity_tol:
                    converged, reason = True, "converged"
                    break
                if not np.all(np.isfinite(y)):
                    reason = "diverged"
                    break
                if s.max_time and time.perf_counter() - t0 > s.max_time:
                    reason = "timeout"
                    break
                # Dual ascent, then the penalty increase.
                lam = lam + rho * c
                lam[~self._eq] = np.maximum(lam[~self._eq], 0.0)
                err = np.where(self._eq, np.abs(c), np.maximum(c, 0.0))
                if s.rho_update == "always":
                    grow = np.ones(self._nc, dtype=bool)
                else:   # only constraints whose violation did not drop enough
                    grow = (err > s.constraint_tol) & (err > s.rho_decrease * prev_c)
                rho = np.where(grow, np.minimum(rho * s.rho_growth, s.rho_max), rho)
                prev_c = err
            if reason in ("diverged", "timeout"):
                break
        elapsed = time.perf_counter() - t0
        x0j = game.stack(x0)
        self.last_stats = {"outer_iterations": outer, "newton_iterations": newton,
                           "stalled_inner_loops": stalls, "rho_max": float(rho.max(initial=0.0)),
                           "G_inf": g_inf, "constraint_violation": viol, "reason": reason,
                           "history": history}
        return self._solution(y, x0, goals, x0j, converged, reason, newton, elapsed)

    def _newton(self, y, p, t0):
        """Inner loop: damped Newton on ``G(y) = 0`` at fixed ``lam``, ``rho``.

        Returns
        -------
        y : ndarray (ny,)
        steps : int
            Newton steps taken.
        g_inf : float
            ``||G(y)||_inf`` at the returned point.
        stalled : bool
            Whether the loop ended after ``max_stalls`` failed line searches.
        """
        s = self.settings
        delta, steps, fails, stalled = s.regularization, 0, 0, False
        for _ in range(s.max_inner):
            p[-1] = delta
            Gv, dy = self._step(y, p)
            Gv, dy = np.asarray(Gv).ravel(), np.asarray(dy).ravel()
            if float(np.max(np.abs(Gv), initial=0.0)) <= s.inner_tol:
                break
            steps += 1
            if not np.all(np.isfinite(dy)):
                delta = max(100 * delta, 1e-6)
                continue
            g0, alpha = float(np.linalg.norm(Gv, s.merit_norm)), 1.0
            for _ in range(s.max_backtracks):
                trial = y + alpha * dy
                if np.linalg.norm(np.asarray(self._G(trial, p)).ravel(), s.merit_norm) \
                        <= (1 - 1e-4 * alpha) * g0:
                    y = trial
                    delta = max(delta / 10, s.regularization)
                    break
                alpha *= 0.5
            else:
                fails += 1
                if fails >= s.max_stalls:      # stalled: let the outer update change the problem
                    stalled = True
                    break
                delta = max(100 * delta, 1e-6)   # no decrease: regularise more and retry
            if s.max_time and time.perf_counter() - t0 > s.max_time:
                break
        p[-1] = 0.0
        Gv = np.asarray(self._G(y, p)).ravel()
        return y, steps, float(np.max(np.abs(Gv), initial=0.0)), stalled

    def _solution(self, y, x0, goals, x0j, converged, reason, newton, elapsed) -> Solution:
        states, inputs = self._unpack(y, x0j)
        viol = self.residuals.violation(states, inputs, x0)
        finite = bool(np.all(np.isfinite(y)))
        status = "solved" if converged and viol <= self.settings.feasibility_tol else (
            "infeasible" if converged else reason)
        costs = (evaluate_costs(self.game, self.potential, states, inputs, goals) if finite
                 else {a: float("nan") for a in self.game.names})
        return Solution(status=status, solver_status=reason, iterations=newton,
                        solve_time_s=elapsed, backend="algames", states=states, inputs=inputs,
                        costs=costs, objective=float(sum(costs.values())),
                        max_violation=viol,
                        min_distances=min_distances(self.game, states) if finite else {},
                        w=y, free=self.game.names)
