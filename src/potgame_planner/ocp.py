"""The constrained trajectory OCP, built once and solved many times.

:class:`TrajectoryOCP` optimises the trajectories of a subset of *free* agents
while the others' trajectories are run-time parameters.  With every agent free
and the summed cost it is the potential OCP of Theorem 2
(:class:`PotentialOCP`); with one agent free and that agent's own cost it is
the agent's best-response problem used by the equilibrium certificate.

Transcription: multiple shooting.  Decision variables and constraints are
ordered stage by stage, which FATROP's structure detection requires::

    w = [X_0, U_0, X_1, U_1, ..., X_{T-1}, U_{T-1}, X_T]
    g = [dyn_0, path_0, dyn_1, path_1, ..., dyn_{T-1}, path_{T-1}, path_T]

``dyn_k = X_{k+1} - f(X_k, U_k)`` (the gap-closing equality leads each stage)
and ``path_k`` holds ``X_0 - x0`` at stage 0, the input constraints at
``U_k`` and the state constraints at ``X_k`` for ``k >= 1``.  Box bounds on
``U_k`` and on ``X_k`` (k >= 1) are variable bounds.

Run-time parameters: the joint initial state ``x0`` (n,), the joint goal
(n,), and the fixed agents' states (T+1 rows) and inputs (T rows).
"""
from __future__ import annotations

import time
from typing import Dict, Mapping, Sequence, Tuple

import casadi as ca
import numpy as np

from .backends import Guess, Instance, Result, make_backend
from .constraints import INPUT, STATE
from .game import Game
from .initial_guess import straight_bowed_guess
from .potential import build_potential
from .settings import SolverSettings
from .solution import Solution, evaluate_costs, min_distances


class TrajectoryOCP:
    """Parametric multiple-shooting OCP over the free agents' trajectories.

    Parameters
    ----------
    game : Game
    settings : SolverSettings, optional
    free : sequence of str, optional
        Agents whose trajectories are decision variables (default: all).
    check_structure : bool
        Run the potential-game structure check (Theorem 2 premise).
    """

    def __init__(self, game: Game, settings: SolverSettings | None = None,
                 free: Sequence[str] | None = None, check_structure: bool = True):
        self.game = game
        self.settings = settings if settings is not None else SolverSettings()
        self.settings.validate()
        self.potential = build_potential(game, check=check_structure)
        names = game.names
        free = names if free is None else tuple(free)
        for n in free:
            if n not in names:
                raise ValueError(f"unknown agent {n!r}")
        self.free = tuple(n for n in names if n in free)
        self.fixed = tuple(n for n in names if n not in free)
        t0 = time.perf_counter()
        self._build()
        self.build_time_s = time.perf_counter() - t0

    # ---------------------------------------------------------------- build
    def _build(self):
        """Symbols, constraint rows, cost, bounds, functions, then the backend."""
        agents = {a.name: a for a in self.game.agents}
        n, m = self.game.state_dim, self.game.input_dim
        self._nf = sum(agents[a].dynamics.state_dim for a in self.free)
        self._mf = sum(agents[a].dynamics.input_dim for a in self.free)
        sym = self._symbols(n - self._nf, m - self._mf)
        gg = self._constraint_rows(sym, agents)
        f = self._cost(sym)
        w = self._decision_vector(sym)
        self._box_bounds(agents)
        self._w, self._p, self._g, self._f = w, sym["p"], gg, f
        self._nw = w.numel()
        self._functions()
        self._index_maps(agents)
        self._backend = make_backend(self.settings.backend, self)

    def _symbols(self, nfix: int, mfix: int) -> dict:
        """Parameters ``p = [x0, goal, vec(Xfix), vec(Ufix)]``, the free
        agents' stage variables ``X``, ``U`` and the joint vectors ``xj``, ``uj``."""
        game, T = self.game, self.game.horizon
        x0 = ca.SX.sym("x0", game.state_dim)
        goal = ca.SX.sym("goal", game.state_dim)
        Xfix = ca.SX.sym("Xfix", nfix, T + 1)
        Ufix = ca.SX.sym("Ufix", mfix, T)
        p = ca.vertcat(x0, goal, ca.vec(Xfix), ca.vec(Ufix))
        X = [ca.SX.sym(f"X{k}", self._nf) for k in range(T + 1)]
        U = [ca.SX.sym(f"U{k}", self._mf) for k in range(T)]
        xj = [self.joint_vector(X[k], Xfix[:, k], "state") for k in range(T + 1)]
        uj = [self.joint_vector(U[k], Ufix[:, k], "input") for k in range(T)]
        return {"x0": x0, "goal": goal, "p": p, "X": X, "U": U, "xj": xj, "uj": uj}

    def _constraint_rows(self, sym: dict, agents) -> ca.SX:
        """``g`` stage by stage (see the module docstring); sets the row bounds,
        the equality flags and the stage of every row."""
        game, T = self.game, self.game.horizon
        X, U, xj, uj = sym["X"], sym["U"], sym["xj"], sym["uj"]
        # Only constraints that involve a free agent matter here.
        cons = game.constraints_of(self.free)
        state_cons = [c for c in cons if c.stage == STATE]
        input_cons = [c for c in cons if c.stage == INPUT]
        # Per-agent step functions for the free agents (own dynamics only).
        steps = {a: agents[a].dynamics.discrete(game.dt) for a in self.free}
        xs_slices, us_slices = self._free_slices(agents)
        sl = game.state_slices()
        free_x0 = ca.vertcat(*[sym["x0"][sl[a]] for a in self.free])
        g, lbg, ubg, eq, stage_of_row = [], [], [], [], []

        def add(expr, is_eq, k):
            expr = ca.vec(expr)
            g.append(expr)
            size = expr.numel()
            lbg.append(np.zeros(size) if is_eq else np.full(size, -np.inf))
            ubg.append(np.zeros(size))
            eq.extend([is_eq] * size)
            stage_of_row.extend([k] * size)

        def add_path(k):
            if k == 0:
                add(X[0] - free_x0, True, 0)
            if k < T:
                for c in input_cons:
                    add(c.expr(game.split_state(xj[k]), game.split_input(uj[k])), c.equality, k)
            if k >= 1:
                for c in state_cons:
                    add(c.expr(game.split_state(xj[k]), None), c.equality, k)

        for k in range(T):
            nxt = [steps[a](X[k][xs_slices[a]], U[k][us_slices[a]]) for a in self.free]
            add(X[k + 1] - ca.vertcat(*nxt), True, k)
            add_path(k)
        add_path(T)
        self._lbg, self._ubg = np.concatenate(lbg), np.concatenate(ubg)
        self._equality = eq
        self._stage_of_row = np.asarray(stage_of_row)
        return ca.vertcat(*g)

    def _cost(self, sym: dict):
        """The summed running/terminal costs of the free agents.  With all
        agents free this is the potential P, R of Theorem 2."""
        T, goal, xj, uj = self.game.horizon, sym["goal"], sym["xj"], sym["uj"]
        L = sum(self.potential.agent_running[a](xj[k], uj[k], goal)
                for a in self.free for k in range(T))
        S = sum(self.potential.agent_terminal[a](xj[T], goal) for a in self.free)
        return L + S

    def _decision_vector(self, sym: dict) -> ca.SX:
        """``w = [X_0, U_0, ..., X_{T-1}, U_{T-1}, X_T]``."""
        parts = []
        for x, u in zip(sym["X"], sym["U"]):
            parts += [x, u]
        parts.append(sym["X"][-1])
        return ca.vertcat(*parts)

    def _box_bounds(self, agents) -> None:
        """Variable bounds: inputs at 0..T-1, states at 1..T (``X_0`` is free:
        the initial-state row fixes it)."""
        T, nf = self.game.horizon, self._nf
        xlo = np.concatenate([agents[a].state_bounds()[0] for a in self.free])
        xhi = np.concatenate([agents[a].state_bounds()[1] for a in self.free])
        ulo = np.concatenate([agents[a].input_bounds()[0] for a in self.free])
        uhi = np.concatenate([agents[a].input_bounds()[1] for a in self.free])
        lbx, ubx = [], []
        for k in range(T + 1):
            lbx.append(np.full(nf, -np.inf) if k == 0 else xlo)
            ubx.append(np.full(nf, np.inf) if k == 0 else xhi)
            if k < T:
                lbx.append(ulo)
                ubx.append(uhi)
        self._lbx, self._ubx = np.concatenate(lbx), np.concatenate(ubx)

    def _functions(self) -> None:
        """Numeric functions of the stacked NLP: ``g``, ``f`` and the
        Lagrangian gradient (for :meth:`kkt_residual`)."""
        w, p, gg, f = self._w, self._p, self._g, self._f
        self._g_fun = ca.Function("g", [w, p], [gg])
        self._f_fun = ca.Function("f", [w, p], [f])
        lam_g = ca.SX.sym("lam_g", gg.numel())
        lam_x = ca.SX.sym("lam_x", self._nw)
        lag = f + ca.dot(lam_g, gg) + ca.dot(lam_x, w)
        self._grad_lag = ca.Function("grad_lag", [w, p, lam_g, lam_x], [ca.gradient(lag, w)])

    # ------------------------------------------------------ backend interface
    @property
    def backend(self):
        """The :class:`~potgame_planner.backends.Backend` of ``settings.backend``."""
        return self._backend

    def nlp(self) -> dict:
        """The stacked NLP ``{"x": w, "p": p, "f": f, "g": g}`` (CasADi SX)."""
        return {"x": self._w, "p": self._p, "f": self._f, "g": self._g}

    def constraint_bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        """Row bounds ``(lbg, ubg)`` of ``g`` (ng,): ``g <= 0`` and ``h = 0``."""
        return self._lbg, self._ubg

    def equality_rows(self) -> list:
        """Per row of ``g``: whether it is an equality (FATROP's ``equality``)."""
        return list(self._equality)

    def joint_vector(self, free_vec, fixed_vec, kind: str):
        """Assemble a joint state (``kind="state"``) or input vector in game order.

        ``free_vec`` stacks the free agents' parts, ``fixed_vec`` the fixed
        agents' (symbolic or numeric columns).
        """
        parts, fi, xi = [], 0, 0
        for a in self.game.agents:
            d = a.dynamics.state_dim if kind == "state" else a.dynamics.input_dim
            if a.name in self.free:
                parts.append(free_vec[fi:fi + d])
                fi += d
            else:
                parts.append(fixed_vec[xi:xi + d])
                xi += d
        return ca.vertcat(*parts)

    def _free_slices(self, agents):
        xs, us, i, j = {}, {}, 0, 0
        for a in self.free:
            d = agents[a].dynamics
            xs[a] = slice(i, i + d.state_dim)
            us[a] = slice(j, j + d.input_dim)
            i += d.state_dim
            j += d.input_dim
        return xs, us

    def _index_maps(self, agents):
        """Index arrays into ``w`` for each free agent's states and inputs."""
        T, nf, mf = self.game.horizon, self._nf, self._mf
        xs, us = self._free_slices(agents)
        stride = nf + mf
        self._x_idx, self._u_idx = {}, {}
        for a in self.free:
            self._x_idx[a] = np.array([[k * stride + i for i in range(xs[a].start, xs[a].stop)]
                                       for k in range(T + 1)])
            self._u_idx[a] = np.array([[k * stride + nf + i for i in range(us[a].start, us[a].stop)]
                                       for k in range(T)])

    # ------------------------------------------------------------ numerics
    def pack(self, states: Mapping[str, np.ndarray], inputs: Mapping[str, np.ndarray]):
        """Free agents' trajectories -> decision vector ``w``."""
        w = np.zeros(self._nw)
        for a in self.free:
            w[self._x_idx[a]] = np.asarray(states[a], float)
            w[self._u_idx[a]] = np.asarray(inputs[a], float)
        return w

    def unpack(self, w) -> Tuple[Dict[str, np.ndarray], Dict[str, np.ndarray]]:
        w = np.asarray(w, float).reshape(-1)
        return ({a: w[self._x_idx[a]] for a in self.free},
                {a: w[self._u_idx[a]] for a in self.free})

    def params(self, x0: Mapping[str, np.ndarray], goals: Mapping[str, np.ndarray],
               fixed_states: Mapping[str, np.ndarray] | None = None,
               fixed_inputs: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
        game, T = self.game, self.game.horizon
        parts = [game.stack(x0), game.stack(goals)]
        if self.fixed:
            if fixed_states is None or fixed_inputs is None:
                raise ValueError(f"trajectories of the fixed agents {self.fixed} are needed")
            Xf = np.vstack([np.asarray(fixed_states[a], float).reshape(T + 1, -1).T
                            for a in self.fixed])
            Uf = np.vstack([np.asarray(fixed_inputs[a], float).reshape(T, -1).T
                            for a in self.fixed])
            parts += [Xf.reshape(-1, order="F"), Uf.reshape(-1, order="F")]
        p = np.concatenate(parts)
        if not np.all(np.isfinite(p)):
            raise ValueError("initial states, goals and fixed trajectories must be finite")
        return p

    def violation(self, w, p, bounds=None) -> float:
        """Largest violation of dynamics, constraints and bounds at ``w`` (>= 0).

        ``inf`` when ``w`` or a constraint value is not finite (a NaN point
        is never feasible).  ``bounds``: optional ``(lbx, ubx)`` used instead
        of the built-in variable bounds (see :meth:`variable_bounds`).
        """
        lbx, ubx = bounds if bounds is not None else (self._lbx, self._ubx)
        g = np.asarray(self._g_fun(w, p)).reshape(-1)
        w = np.asarray(w, float).reshape(-1)
        if not (np.all(np.isfinite(g)) and np.all(np.isfinite(w))):
            return float("inf")
        v = [np.max(np.maximum(self._lbg - g, g - self._ubg), initial=0.0),
             np.max(np.maximum(lbx - w, w - ubx), initial=0.0)]
        return float(max(0.0, *v))

    def variable_bounds(self, input_bounds: Mapping[str, Tuple[np.ndarray, np.ndarray]]
                        | None = None) -> Tuple[np.ndarray, np.ndarray]:
        """Variable bounds ``(lbx, ubx)``, optionally with per-solve input boxes.

        Parameters
        ----------
        input_bounds : mapping name -> (lo (m_i,), hi (m_i,)), optional
            For the named free agents, this input box replaces the agent's
            own input bounds at every step ``0..T-1`` of one solve (e.g. a
            receding-horizon planner bounding a human's predicted speed
            around its measured speed).
        """
        if not input_bounds:
            return self._lbx, self._ubx
        lbx, ubx = self._lbx.copy(), self._ubx.copy()
        for name, (lo, hi) in input_bounds.items():
            if name not in self._u_idx:
                raise ValueError(f"input_bounds: {name!r} is not a free agent")
            lo = np.asarray(lo, float).reshape(-1)
            hi = np.asarray(hi, float).reshape(-1)
            m = self._u_idx[name].shape[1]
            if lo.size != m or hi.size != m or np.any(np.isnan(lo)) or np.any(np.isnan(hi)) \
                    or np.any(lo > hi):
                raise ValueError(f"input_bounds[{name!r}] must be two vectors of {m} "
                                 f"numbers with lo <= hi")
            lbx[self._u_idx[name]] = lo
            ubx[self._u_idx[name]] = hi
        return lbx, ubx

    def kkt_residual(self, w, p, lam_g, lam_x) -> Dict[str, float]:
        """Infinity norm of the Lagrangian gradient over each free agent's variables.

        With the shared multipliers of the joint solve, agent ``i``'s block is
        exactly the stationarity residual of agent ``i``'s own KKT system
        (its cost differs from the potential by terms free of its variables).
        """
        grad = np.asarray(self._grad_lag(w, p, lam_g, lam_x)).reshape(-1)
        return {a: float(np.max(np.abs(np.concatenate([grad[self._x_idx[a]].ravel(),
                                                         grad[self._u_idx[a]].ravel()]))))
                for a in self.free}

    def solve(self, x0: Mapping[str, np.ndarray], goals: Mapping[str, np.ndarray],
              initial: Tuple[Mapping, Mapping] | None = None,
              warm_start: "Solution | None" = None,
              fixed_states: Mapping[str, np.ndarray] | None = None,
              fixed_inputs: Mapping[str, np.ndarray] | None = None,
              input_bounds: Mapping[str, Tuple[np.ndarray, np.ndarray]] | None = None
              ) -> Solution:
        """Solve from initial states ``x0`` toward ``goals``.

        Parameters
        ----------
        x0, goals : mapping name -> ndarray (n_i,)
            For every agent of the game (fixed ones too).
        initial : (states, inputs), optional
            Initial guess per free agent, arrays (T+1, n_i) and (T, m_i).
        warm_start : Solution, optional
            A previous solution of this OCP (its primal point, and duals when
            ``warm_start_duals``); overrides ``initial``.
        fixed_states, fixed_inputs : mapping, optional
            Trajectories of the fixed agents (required if any).
        input_bounds : mapping name -> (lo, hi), optional
            Per-solve input boxes of some free agents (see
            :meth:`variable_bounds`); ``status`` checks feasibility against them.

        Returns
        -------
        Solution
            ``status == "solved"`` only if the solver converged *and* the
            largest violation is at most ``settings.feasibility_tol``.
        """
        p = self.params(x0, goals, fixed_states, fixed_inputs)
        lbx, ubx = self.variable_bounds(input_bounds)
        problem = Instance(self, p, lbx, ubx, fixed_states or {}, fixed_inputs or {})
        if warm_start is not None:
            guess = Guess(np.asarray(warm_start.w, float), warm_start)
        else:
            if initial is None:
                initial = straight_bowed_guess(self.game, x0, goals, self.settings.init_bow)
            guess = Guess(self.pack(*initial))
        return self._backend.solve(problem, x0, goals, guess)

    def make_solution(self, problem: Instance, goals: Mapping[str, np.ndarray],
                      result: Result) -> Solution:
        """The :class:`Solution` of a backend's ``result`` on ``problem``.

        A converged status (``"solved"``, ``"acceptable"``) becomes
        ``"solved"`` only if the largest violation (against this solve's
        bounds) is at most ``settings.feasibility_tol``, else ``"infeasible"``.
        """
        w = np.asarray(result.w, float).reshape(-1)
        viol = self.violation(w, problem.p, (problem.lbx, problem.ubx))
        status = result.status
        if status in ("solved", "acceptable"):
            status = "solved" if viol <= self.settings.feasibility_tol else "infeasible"
        states, inputs = self.unpack(w)
        all_states = dict(states)
        all_inputs = dict(inputs)
        for a in self.fixed:
            all_states[a] = np.asarray(problem.fixed_states[a], float)
            all_inputs[a] = np.asarray(problem.fixed_inputs[a], float)
        costs = evaluate_costs(self.game, self.potential, all_states, all_inputs, goals)
        return Solution(
            status=status, solver_status=result.solver_status, iterations=result.iterations,
            solve_time_s=result.solve_time_s, backend=self.settings.backend,
            states=all_states, inputs=all_inputs, costs=costs, objective=result.objective,
            max_violation=viol, min_distances=min_distances(self.game, all_states), w=w,
            lam_g=result.lam_g, lam_x=result.lam_x, free=self.free)


class PotentialOCP(TrajectoryOCP):
    """The single OCP of Theorem 2: every agent free, cost = sum of agents' costs.

    Refuses games whose costs couple agents (:class:`NotAPotentialGameError`).
    """

    def __init__(self, game: Game, settings: SolverSettings | None = None):
        super().__init__(game, settings, free=None, check_structure=True)
