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

Two phases:

1. *Active set* (at most ``active_steps`` steps): ``A = {equalities} U
   {inequalities with a positive AL multiplier and c > -eps} U {violated
   inequalities}`` (a positive multiplier means active, by complementarity),
   as in ALTRO; rows that become violated join ``A``.
2. *Feasibility* (if phase 1 has not reached the tolerance): only the
   equalities stay in equality mode, inequalities are penalised only where
   violated.  This handles degenerate active sets (two active rows with
   parallel gradients, e.g. a speed norm bound and a box bound both active
   at ``u = (s, 0, 0)``), where forcing both to zero converges slowly.

The most feasible point seen is returned.  The first-order change of the
potential does not depend on the direction of the projection (at the AL
solution ``grad P = -C' lam``, so ``dP = lam' c``), hence a plain Euclidean
metric.
"""
from __future__ import annotations

import numpy as np

from .ilqr import ilqr

WX = 1.0      # proximity weight of the states (inputs: 1)


def project(solver, tol: float, max_steps: int = 8, penalty: float = 1e6,
            eps_active: float = 1e-3, active_steps: int = 3) -> tuple[int, float]:
    """Polish the workspace trajectory of ``solver`` in place.

    Parameters
    ----------
    solver : AltroSolver
        Its workspace holds the AL solution (``X``, ``U``), the updated
        multipliers (``Lam``, ``LamT``) and the constraint values (``C``, ``CT``).
    tol : float
        Stop when the largest violation is at most this.
    max_steps : int
        Gauss-Newton steps at most (both phases).
    penalty : float
        ``M``: penalty weight of the constraint rows during the projection.
    eps_active : float
        An inequality with a positive AL multiplier is active if ``c > -eps_active``.
    active_steps : int
        Steps of the active-set phase before the feasibility phase takes over.

    Returns
    -------
    steps : int
        Backward passes used.
    violation : float
        Largest violation at the returned point.
    """
    ws, fns = solver.ws, solver.fns
    viol = solver.violation()
    if viol <= tol:
        return 0, viol
    saved = {k: getattr(ws, k).copy() for k in ("Lam", "Mu", "S", "LamT", "MuT", "ST", "W")}
    ineq, ineqT = ~solver.eq, ~solver.eqT
    active = solver.eq | (ineq & (((ws.Lam > 0) & (ws.C > -eps_active)) | (ws.C > 0)))
    activeT = solver.eqT | (ineqT & (((ws.LamT > 0) & (ws.CT > -eps_active)) | (ws.CT > 0)))
    steps = 0
    best = (viol, ws.X.copy(), ws.U.copy())
    try:
        ws.Xr[...] = ws.X
        ws.Ur[...] = ws.U
        ws.W[:] = (0.0, WX, 1.0)
        ws.Lam[...] = 0.0
        ws.LamT[...] = 0.0
        ws.Mu[...] = penalty * solver.mask
        ws.MuT[...] = penalty
        while steps < max_steps:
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
                best = (viol, ws.X.copy(), ws.U.copy())
            if viol <= tol or res.failed:
                break
            if steps < active_steps:
                active |= ineq & (ws.C > 0)
                activeT |= ineqT & (ws.CT > 0)
            # Multiplier step of the projection's own augmented Lagrangian: the
            # residual then shrinks geometrically without an ill-conditioning M.
            t = ws.Lam + ws.Mu * ws.C
            ws.Lam[...] = np.where(active, t, np.maximum(t, 0.0)) * solver.mask
            tT = ws.LamT + ws.MuT * ws.CT
            ws.LamT[:] = np.where(activeT, tT, np.maximum(tT, 0.0))
    finally:
        for k, v in saved.items():
            getattr(ws, k)[...] = v
    if best[0] < viol:                                  # keep the most feasible point
        viol = best[0]
        ws.X[...] = best[1]
        ws.U[...] = best[2]
        fns["constraints"]()
    return steps, viol
