"""ALTRO for a :class:`~potgame_planner.ocp.TrajectoryOCP`: the AL outer loop.

Algorithm 1 of the paper, as implemented here:

1. Initial controls (the previous solution's inputs for a warm start, else
   the inputs of :func:`~potgame_planner.initial_guess.straight_bowed_guess`
   clipped to the input box) are rolled out from ``x0``.  iLQR needs a
   dynamically feasible trajectory; rolling out the bowed guess's inputs
   keeps the agents' paths bowed apart ("keep right") instead of sending
   them all through the centre as a straight-line guess would.  For the
   unicycle the rollout reproduces the bowed path up to the first step
   (which uses the given initial heading instead of the path's).
2. Augmented-Lagrangian loop: minimise the AL merit by iLQR
   (:func:`~potgame_planner.altro.ilqr.ilqr`; loose inner tolerance
   ``altro_inner_tol`` while far from feasible, ``tol`` near the end), then
   update the multipliers ``lam <- max(0, lam + mu c)`` (inequalities
   ``c <= 0``) or ``lam + mu h`` (equalities).  Stop when the PHR measure
   ``max |max(c, -lam/mu)|`` (violation, and complementarity of positive
   multipliers) is below ``altro_constraint_tol``; else grow the penalty
   ``mu <- min(phi mu, mu_max)`` of every row whose measure did not shrink
   to a quarter of its previous value (per row: rows already converging keep
   their penalty, which keeps the subproblems well conditioned).
3. Active-set projection (:func:`~potgame_planner.altro.projection.project`)
   until the violation is at most ``1e-3 * feasibility_tol``.
4. Multipliers in the TrajectoryOCP layout: the AL multipliers for the
   constraint rows and bounds, the costates (one backward sweep) for the
   dynamics, so ``TrajectoryOCP.kkt_residual`` and the certificate work.

Warm starts reuse the previous inputs *and* the multipliers and penalties
(:class:`AltroWarmStart`, attached to every ALTRO solution as
``solution.altro_warm``; :func:`shift_solution` shifts all of them for a
receding horizon).  A warm start from another backend's solution reuses its
inputs and NLP multipliers with the initial penalty.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Mapping

import numpy as np

from ..backends import Guess, Instance, IpoptBackend, Result
from .codegen import compile_functions, finish, log
from .ilqr import Workspace, ilqr
from .problem import AltroProblem
from .projection import project


@dataclass
class AltroWarmStart:
    """Solver state carried by an ALTRO solution for the next solve.

    Attributes
    ----------
    U : ndarray (nu, T)
        The free agents' inputs (column k = step k).
    Lam, Mu : ndarray (nc, T)
        Stage-row multipliers and penalties.
    LamT, MuT : ndarray (n_st,)
        Terminal-row multipliers and penalties.
    """

    U: np.ndarray
    Lam: np.ndarray
    Mu: np.ndarray
    LamT: np.ndarray
    MuT: np.ndarray

    def shifted(self, steps: int = 1) -> "AltroWarmStart":
        """Shift by ``steps`` stages (receding horizon); the last column is repeated."""
        def sh(a):
            if steps <= 0:
                return a.copy()
            out = np.concatenate([a[:, steps:], np.repeat(a[:, -1:], min(steps, a.shape[1]),
                                                          axis=1)], axis=1)
            return out[:, :a.shape[1]]
        return AltroWarmStart(sh(self.U), sh(self.Lam), sh(self.Mu), self.LamT.copy(),
                              self.MuT.copy())


class AltroSolver:
    """ALTRO backend of one TrajectoryOCP (built once, solves many times).

    Parameters
    ----------
    ocp : TrajectoryOCP
        Its layout (index maps, bounds, constraint rows) must be built.

    Attributes
    ----------
    codegen : dict
        What :func:`~potgame_planner.altro.codegen.compile_functions` did
        (``compiled``, ``path``, ``cached``, ``compile_time_s``, ``reason``,
        ``flags``); updated when a background build finishes.
    path : str
        How the next solve runs: ``"altro-compiled"``, ``"altro-vm"``
        (CasADi's virtual machine), ``"ipopt-while-compiling"``
        (``altro_codegen: background`` and the structure's library not built
        yet: IPOPT on this OCP stands in) or ``"ipopt-compile-failed"``
        (that build failed: IPOPT stays, logged once).

    Notes
    -----
    The switch from the IPOPT stand-in to the compiled code happens at the
    start of the first solve after the build process exited (one log line);
    from then on every solve is exactly the one a cached start would run.
    """

    def __init__(self, ocp):
        self.ocp = ocp
        self.settings = s = ocp.settings
        self.prob = prob = AltroProblem(ocp)
        funcs, self.codegen, self._job = compile_functions(prob, s.altro_codegen,
                                                           s.altro_cache_dir or None,
                                                           s.altro_riccati)
        self.ws = Workspace(prob, self.codegen["riccati"])
        self._standin = None
        if funcs is not None:
            self._use(funcs)
        else:
            self._standin = IpoptBackend(ocp)
            self.path = "ipopt-while-compiling" if self._job else "ipopt-compile-failed"
        if self._job is not None:
            log.warning("altro: no compiled code for this problem structure in %s yet; "
                        "planning with IPOPT while it compiles in the background",
                        self._job.root)
        T = prob.T
        self.mask = np.ones((prob.nc, T), order="F")
        self.mask[prob.n_in:, 0] = 0.0           # no state rows at x_0 (it is given)
        self.eq = np.asfortranarray(np.repeat(prob.eq_stage[:, None], T, axis=1))
        self.eqT = prob.eq_term.copy()
        self._stats = {}

    # ---------------------------------------------------- compiled code
    def _use(self, funcs) -> None:
        """Run the solves on ``funcs`` (bound to the workspace arrays)."""
        self.funcs = funcs
        if self.codegen["riccati"] != self.ws.riccati:      # a failed loops build: VM
            self.ws = Workspace(self.prob, self.codegen["riccati"])
        self.fns = self.ws.bind(funcs, self.codegen["path"])
        self.path = "altro-compiled" if self.codegen["compiled"] else "altro-vm"

    @property
    def compiling(self) -> bool:
        """A background build of this structure's library is running (or not yet collected)."""
        return self._job is not None

    def _check_build(self) -> None:
        """Switch to the compiled code if the background build has finished."""
        result = self._job.poll()
        if result is None:
            return
        self._job = None
        if not result["ok"]:
            self.codegen = dict(self.codegen, reason=f"compilation failed: {result['reason']}")
            self.path = "ipopt-compile-failed"
            log.warning("altro: background compilation failed (%s); planning continues "
                        "with IPOPT", result["reason"])
            return
        funcs, self.codegen, _ = finish(self.prob, result, self.codegen)
        self._use(funcs)
        self._standin = None
        log.info("altro: compiled code ready %.1f s after the build started (%s); "
                 "switching from IPOPT to altro", result["elapsed_s"], result["path"])

    def wait_for_compile(self, timeout_s: float | None = None) -> str:
        """Block until a background build is done, switch to it; returns :attr:`path`.

        Raises ``subprocess.TimeoutExpired`` after ``timeout_s``.
        """
        if self._job is not None:
            self._job.wait(timeout_s)
            self._check_build()
        return self.path

    # ----------------------------------------------------------- helpers
    def violation(self) -> float:
        """Largest violation of the rows in ``ws.C``/``ws.CT`` (dynamics hold by rollout)."""
        ws = self.ws
        v = np.where(self.eq, np.abs(ws.C), np.maximum(ws.C, 0.0)) * self.mask
        vT = np.where(self.eqT, np.abs(ws.CT), np.maximum(ws.CT, 0.0))
        return float(max(np.max(v, initial=0.0), np.max(vT, initial=0.0)))

    def complementarity(self, per_row: bool = False):
        """PHR stopping measure: ``max |max(c, -lam/mu)|`` (inequalities), ``max |h|``.

        It is the violation where a row is violated and ``min(-c, lam/mu)``
        where it holds: small only when violations are small *and* every
        positive multiplier sits on a (nearly) active constraint, i.e. when the
        multiplier update has converged.
        """
        ws = self.ws
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.where(self.eq, np.abs(ws.C),
                         np.abs(np.maximum(ws.C, -ws.Lam / np.maximum(ws.Mu, 1e-300))))
            rT = np.where(self.eqT, np.abs(ws.CT),
                          np.abs(np.maximum(ws.CT, -ws.LamT / np.maximum(ws.MuT, 1e-300))))
        r = r * self.mask
        m = float(max(np.max(r, initial=0.0), np.max(rT, initial=0.0)))
        return (m, r, rT) if per_row else m

    def _merit(self) -> float:
        ws = self.ws
        ws.alpha[0] = 0.0
        self.fns["forward"]()                    # rollout of U with delta x = 0: merit of X, U
        return float(ws.Jn[0])

    def _rollout(self, U0: np.ndarray) -> None:
        ws = self.ws
        ws.U[...] = U0
        ws.L[...] = np.tile(np.eye(self.prob.nu), (1, self.prob.T))   # K = 0, d = 0
        ws.Y[...] = 0.0
        ws.y[...] = 0.0
        ws.alpha[0] = 0.0
        self.fns["forward"]()
        ws.X[...] = ws.Xn

    def _initial_controls(self, guess: Guess):
        """Inputs ``U (nu, T)`` to roll out, and the AL state to start from (or None)."""
        prob, s = self.prob, self.settings
        warm = guess.warm
        _, U = prob.unpack(guess.w)
        if warm is None:
            return U, None
        aw = warm.altro_warm
        if isinstance(aw, AltroWarmStart) and aw.Lam.shape == self.ws.Lam.shape:
            return aw.U, aw
        if warm.lam_g is None or warm.lam_x is None:
            return U, None
        # another backend's solution: its NLP multipliers, the initial penalty
        Lam, LamT = prob.from_nlp_duals(np.asarray(warm.lam_g), np.asarray(warm.lam_x))
        mu = s.altro_penalty_init
        return U, AltroWarmStart(U, Lam * self.mask, mu * self.mask, LamT,
                                 np.full(prob.n_st, mu))

    def _load(self, x0f, P, PT, duals) -> None:
        """This solve's data and starting multipliers/penalties into the workspace."""
        ws, s = self.ws, self.settings
        ws.x0[:] = x0f
        ws.P[...] = P
        ws.PT[:] = PT
        ws.W[:] = (1.0, 0.0, 0.0)
        ws.Xr[...] = 0.0
        ws.Ur[...] = 0.0
        ws.S[...] = self.eq
        ws.ST[:] = self.eqT
        mu0, mu_max = s.altro_penalty_init, s.altro_penalty_max
        if duals is not None:
            ws.Lam[...] = duals.Lam * self.mask
            ws.Mu[...] = np.clip(duals.Mu, mu0, mu_max) * self.mask
            ws.LamT[:] = duals.LamT
            ws.MuT[:] = np.clip(duals.MuT, mu0, mu_max)
        else:
            ws.Lam[...] = 0.0
            ws.LamT[:] = 0.0
            ws.Mu[...] = mu0 * self.mask
            ws.MuT[:] = mu0

    def _update_multipliers(self) -> None:
        """``lam <- lam + mu c``, clipped at 0 for inequalities."""
        ws = self.ws
        t = ws.Lam + ws.Mu * ws.C
        ws.Lam[...] = np.where(self.eq, t, np.maximum(t, 0.0)) * self.mask
        tT = ws.LamT + ws.MuT * ws.CT
        ws.LamT[:] = np.where(self.eqT, tT, np.maximum(tT, 0.0))

    def _augmented_lagrangian(self, deadline):
        """Step 2 of the module docstring -> ``(status, iterations, outer, violation)``."""
        ws, fns, s = self.ws, self.fns, self.settings
        fns["constraints"]()
        viol = self.violation()
        con_tol, phi, mu_max = s.altro_constraint_tol, s.altro_penalty_scaling, \
            s.altro_penalty_max
        iters, outer, status = 0, 0, "max_outer_iterations"
        rows_prev, rowsT_prev = 0.0, 0.0
        for outer in range(1, s.altro_max_outer + 1):
            J = self._merit()
            tol = s.tol if viol <= 10 * con_tol else s.altro_inner_tol
            res = ilqr(ws, fns, J, tol, s.max_iter - iters, deadline=deadline)
            iters += res.iterations
            fns["constraints"]()
            viol = self.violation()
            comp, rows, rowsT = self.complementarity(per_row=True)
            self._update_multipliers()
            if res.failed:
                status = "ilqr_failed"
                break
            if comp <= con_tol and res.converged:
                status = "solved"
                break
            if iters >= s.max_iter:
                status = "max_iterations"
                break
            if deadline is not None and time.perf_counter() > deadline:
                status = "timeout"
                break
            # Raise the penalty of the rows whose measure did not shrink enough.
            # (per row, against the row's own previous measure; a row that just
            # became violated grows at once).
            grow = rows > np.maximum(con_tol, 0.25 * rows_prev)
            growT = rowsT > np.maximum(con_tol, 0.25 * rowsT_prev)
            rows_prev, rowsT_prev = rows, rowsT
            ws.Mu[...] = np.where(grow, np.minimum(ws.Mu * phi, mu_max), ws.Mu)
            ws.MuT[:] = np.where(growT, np.minimum(ws.MuT * phi, mu_max), ws.MuT)
        return status, iters, outer, viol

    def _polish(self, status: str, viol: float, deadline):
        """Step 3: the projection after a converged AL loop -> ``(status, steps, violation)``."""
        s = self.settings
        if status != "solved":
            return status, 0, viol
        target = 1e-3 * s.feasibility_tol
        steps, viol = project(self, target, deadline=deadline)
        if viol > target:
            status = "projection_failed" if viol > s.feasibility_tol else "solved"
        return status, steps, viol

    # -------------------------------------------------------------- solve
    def solve(self, problem: Instance, x0: Mapping, goals: Mapping, guess: Guess):
        """Solve the OCP (the :class:`~potgame_planner.backends.Backend` protocol).

        Parameters
        ----------
        problem : Instance
            Parameters and variable bounds of this solve.
        x0, goals : mapping name -> ndarray (n_i,)
        guess : Guess
            Its inputs are rolled out from ``x0``; an ALTRO warm start's
            multipliers and penalties (or another backend's NLP multipliers)
            are reused.

        Returns
        -------
        Solution
            With ``altro_warm`` (:class:`AltroWarmStart`) and ``altro_stats``
            (dict) attached; while the code compiles, IPOPT's solution
            (``backend = "ipopt"``, ``altro_stats = {"path": ...}``).
        """
        if self._job is not None:
            self._check_build()
        if self._standin is not None:
            sol = self._standin.solve(problem, x0, goals, guess)
            sol.backend = "ipopt"
            sol.altro_stats = {"path": self.path}
            self._stats = dict(sol.altro_stats)
            return sol
        prob, ws, fns, s = self.prob, self.ws, self.fns, self.settings
        ulo, uhi = prob.input_box(problem.lbx, problem.ubx)
        x0f, P, PT = prob.stage_params(problem.p, ulo, uhi)
        U0, duals = self._initial_controls(guess)
        t0 = time.perf_counter()
        deadline = t0 + s.max_wall_time_s if s.max_wall_time_s > 0 else None
        self._load(x0f, P, PT, duals)
        self._rollout(np.clip(U0, np.clip(ulo.T, -1e20, 1e20), np.clip(uhi.T, -1e20, 1e20)))
        status, iters, outer, viol_al = self._augmented_lagrangian(deadline)
        t_al = time.perf_counter()
        status, proj_steps, viol = self._polish(status, viol_al, deadline)
        iters += proj_steps
        fns["adjoint"]()
        elapsed = time.perf_counter() - t0
        lam_g, lam_x = prob.to_nlp_duals(ws.Lam, ws.LamT, -ws.costate)
        w = prob.pack(ws.X, ws.U)
        sol = problem.solution(goals, Result(
            w=w, lam_g=lam_g, lam_x=lam_x, objective=float(self.ocp._f_fun(w, problem.p)),
            status=status, solver_status=status, iterations=iters, solve_time_s=elapsed))
        sol.altro_warm = AltroWarmStart(ws.U.copy(), ws.Lam.copy(), ws.Mu.copy(),
                                        ws.LamT.copy(), ws.MuT.copy())
        sol.altro_stats = {"outer_iterations": outer, "ilqr_iterations": iters - proj_steps,
                           "projection_steps": proj_steps, "al_violation": viol_al,
                           "violation": viol, "al_time_s": t_al - t0,
                           "compiled": self.codegen["compiled"], "path": self.path,
                           "stationarity": float(np.max(np.abs(ws.Gu), initial=0.0))}
        self._stats = dict(sol.altro_stats)
        return sol

    def stats(self) -> dict:
        """Statistics of the last solve."""
        return dict(self._stats)


def shift_solution(ocp, solution, steps: int = 1):
    """A copy of ``solution`` shifted ``steps`` stages ahead, for a warm start.

    States, inputs (the last input repeated, the shifted tail rolled out with
    it), the NLP vector ``w`` and, for ALTRO solutions, the AL multipliers and
    penalties move ``steps`` stages earlier; the NLP duals are dropped for the
    other backends.

    Parameters
    ----------
    ocp : TrajectoryOCP
        The OCP that produced ``solution``.
    solution : Solution
    steps : int
        Stages to shift (>= 0).
    """
    game, T = ocp.game, ocp.game.horizon
    states, inputs = {}, {}
    for a in game.agents:
        X = np.asarray(solution.states[a.name], float)
        U = np.asarray(solution.inputs[a.name], float)
        k = min(steps, T)
        U2 = np.vstack([U[k:], np.repeat(U[-1:], k, axis=0)])
        f = a.dynamics.discrete(game.dt)
        X2 = [x for x in X[k:]]
        for j in range(T + 1 - len(X2)):
            X2.append(np.asarray(f(X2[-1], U2[T - k + j])).ravel())
        states[a.name], inputs[a.name] = np.array(X2), U2
    w = ocp.pack({a: states[a] for a in ocp.free}, {a: inputs[a] for a in ocp.free})
    out = replace(solution, states=states, inputs=inputs, w=w, lam_g=None, lam_x=None,
                  certificate=None)
    aw = solution.altro_warm
    if isinstance(aw, AltroWarmStart):
        out.altro_warm = aw.shifted(steps)
    return out
