"""ALTRO's solution polishing: project the AL solution onto its active constraints.

The augmented-Lagrangian loop stops once the PHR measure is below
``altro_constraint_tol`` (1e-3 by default); the result is dynamically
feasible (iLQR trajectories are rollouts) but violates active constraints by
up to that much.  The projection looks for the point closest to the AL
solution ``z_bar = (X_bar, U_bar)`` that satisfies them,

    min  1/2 |x - x_bar|^2 + 1/2 |u - u_bar|^2   over rollouts from x0
    s.t. c_i(x, u) = 0  (i in A),   c_j(x, u) <= 0  (other inequalities),

by Gauss-Newton steps.  Each step is one Riccati backward pass and one
rollout of the same compiled functions as iLQR, with the potential switched
off (``wP = 0``), the proximity term on, the rows of ``A`` in equality mode,
and a penalty ``M = 1e6`` plus the projection's own multipliers on every row
(a multiplier step after each Gauss-Newton step removes the ``O(1/M)``
residual a pure penalty would leave, without an ill-conditioning ``M``).
Because every step is a rollout of the nonlinear dynamics, the dynamics stay
satisfied to rounding; the active rows converge quadratically (Gauss-Newton
on a zero-residual problem).

Two passes, the second only if the first has not reached the tolerance:

1. ALTRO's: an *active-set* phase (at most ``active_steps`` steps) with
   ``A = {equalities} U {inequalities with a positive AL multiplier and
   c > -eps} U {violated inequalities}`` (a positive multiplier means
   active, by complementarity); rows that become violated join ``A``.  Then
   a *feasibility* phase: only the equalities stay in equality mode,
   inequalities are penalised only where violated.  Each step ends with the
   multiplier step above.
2. *Rescue* (at most ``rescue_steps`` steps), again from the AL solution:
   the feasibility phase without multiplier steps (pure
   Gauss-Newton on the penalised residual, which leaves an ``O(1/M)``
   offset, ~1e-7 on the receding rod problem, well inside its 1e-5
   feasibility tolerance).  Degenerate active sets -- two active rows with
   parallel gradients, e.g. a speed norm bound and a box bound both active
   at ``u = (s, 0, 0)``, or several swept keep-out points of one person --
   make pass 1's multiplier steps overshoot and oscillate.  Measured in a
   lockstep closed loop of the rod scenario (simulator and receding-horizon
   planner without ROS, T = 5, 9 runs x 120 cycles, 8 of them with gusts
   and pose noise): altro's failed solves went from 49 (44 of them
   ``projection_failed``) to 13 (5), while the four-unicycle benchmark
   stayed at 200/200.  Restarting the rescue from pass 1's most feasible
   point instead of the AL solution left 33; pinning inputs whose box is a
   point (a person's zero turn rate) as one equality row did not help.

The most feasible point seen is returned.  The first-order change of the
potential does not depend on the direction of the projection (at the AL
solution ``grad P = -C' lam``, so ``dP = lam' c``), hence a plain Euclidean
metric.  Both passes stop at the solve's deadline.

"""
from __future__ import annotations

import time

import numpy as np

from .ilqr import ilqr

WX = 1.0      # proximity weight of the states (inputs: 1)


def project(solver, tol: float, max_steps: int = 8, penalty: float = 1e6,
            eps_active: float = 1e-3, active_steps: int = 3,
            rescue_steps: int = 8, deadline: float | None = None) -> tuple[int, float]:
    """Polish the workspace trajectory of ``solver`` in place.

    Parameters
    ----------
    solver : AltroSolver
        Its workspace holds the AL solution (``X``, ``U``), the updated
        multipliers (``Lam``, ``LamT``) and the constraint values (``C``, ``CT``).
    tol : float
        Stop when the largest violation is at most this.
    max_steps : int
        Gauss-Newton steps at most in pass 1 (both phases).
    penalty : float
        ``M``: penalty weight of the constraint rows during the projection.
    eps_active : float
        An inequality with a positive AL multiplier is active if ``c > -eps_active``.
    active_steps : int
        Steps of the active-set phase before the feasibility phase takes over.
    rescue_steps : int
        Gauss-Newton steps at most in pass 2 (0 = no rescue pass).
    deadline : float, optional
        ``time.perf_counter()`` value after which no further step starts.

    Returns
    -------
    steps : int
        Backward passes used.
    violation : float
        Largest violation at the returned point.
    """
    ws = solver.ws
    viol = solver.violation()
    if viol <= tol:
        return 0, viol
    saved = {k: getattr(ws, k).copy() for k in ("Lam", "Mu", "S", "LamT", "MuT", "ST", "W")}
    ineq, ineqT = ~solver.eq, ~solver.eqT
    active = solver.eq | (ineq & (((ws.Lam > 0) & (ws.C > -eps_active)) | (ws.C > 0)))
    activeT = solver.eqT | (ineqT & (((ws.LamT > 0) & (ws.CT > -eps_active)) | (ws.CT > 0)))
    best = [viol, ws.X.copy(), ws.U.copy()]
    steps = 0
    try:
        ws.Xr[...] = ws.X
        ws.Ur[...] = ws.U
        ws.W[:] = (0.0, WX, 1.0)
        steps = _gauss_newton(solver, tol, best, max_steps, penalty, active, activeT,
                              active_steps, True, deadline)
        if best[0] > tol and rescue_steps > 0 and not _past(deadline):
            ws.X[...] = ws.Xr                       # again from the AL solution
            ws.U[...] = ws.Ur
            steps += _gauss_newton(solver, tol, best, rescue_steps, penalty, solver.eq,
                                   solver.eqT, 0, False, deadline)
    finally:
        for k, v in saved.items():
            getattr(ws, k)[...] = v
    ws.X[...] = best[1]                                 # the most feasible point seen
    ws.U[...] = best[2]
    solver.fns["constraints"]()
    return steps, best[0]


def _past(deadline) -> bool:
    return deadline is not None and time.perf_counter() > deadline


def _gauss_newton(solver, tol, best, max_steps, penalty, active, activeT, active_steps,
                  multiplier_steps, deadline=None):
    """One pass of projection steps from the workspace trajectory; updates ``best``.

    ``active``/``activeT``: rows in equality mode during the first
    ``active_steps`` steps (afterwards only the equalities).  Returns the
    number of backward passes.
    """
    ws, fns = solver.ws, solver.fns
    ineq, ineqT = ~solver.eq, ~solver.eqT
    active, activeT = active.copy(), activeT.copy()
    ws.Lam[...] = 0.0
    ws.LamT[...] = 0.0
    ws.Mu[...] = penalty * solver.mask
    ws.MuT[...] = penalty
    steps = 0
    while steps < max_steps and not _past(deadline):
        if steps == active_steps:
            # Feasibility phase: inequalities only penalised when violated.
            active, activeT = solver.eq, solver.eqT
            ws.Lam[...] = np.where(active, ws.Lam, np.maximum(ws.Lam, 0.0))
            ws.LamT[:] = np.where(activeT, ws.LamT, np.maximum(ws.LamT, 0.0))
        ws.S[...] = active
        ws.ST[...] = activeT
        ws.alpha[0] = 0.0
        fns["forward"]()                          # merit of the current point
        res = ilqr(ws, fns, float(ws.Jn[0]), tol=0.0, max_iter=1)
        steps += res.iterations
        fns["constraints"]()
        viol = solver.violation()
        if viol < best[0]:
            best[:] = [viol, ws.X.copy(), ws.U.copy()]
        if viol <= tol or res.failed:
            break
        if steps < active_steps:
            active |= ineq & (ws.C > 0)
            activeT |= ineqT & (ws.CT > 0)
        if multiplier_steps:
            # Multiplier step of the projection's own augmented Lagrangian: the
            # residual then shrinks geometrically without an ill-conditioning M.
            t = ws.Lam + ws.Mu * ws.C
            ws.Lam[...] = np.where(active, t, np.maximum(t, 0.0)) * solver.mask
            tT = ws.LamT + ws.MuT * ws.CT
            ws.LamT[:] = np.where(activeT, tT, np.maximum(tT, 0.0))
    return steps
