"""iLQR on an augmented Lagrangian: the symbolic stage model and the inner loop.

Everything that runs per iteration is a CasADi function over the whole
horizon (built here from :class:`~potgame_planner.altro.problem.AltroProblem`
and compiled by :mod:`~potgame_planner.altro.codegen`):

``backward``
    the Riccati recursion as a ``mapaccum`` over the stages in reverse order;
    each stage expands the augmented-Lagrangian stage cost (exact Hessian of
    the potential, Gauss-Newton ``mu * grad(c) grad(c)'`` for the constraint
    rows plus the exact curvature of convex quadratic rows), forms ``Q_xx,
    Q_uu, Q_ux``, factors ``Q_uu + rho I = L L'`` by an unrolled Cholesky and
    returns the gains in factored form (``L_k``, ``Y_k = L^-1 Q_ux``,
    ``y_k = L^-1 Q_u``, i.e. ``K = -L'^-1 Y``, ``d = -L'^-1 y``), the
    expected-decrease terms ``d' Q_u``, ``d' Q_uu d`` and the smallest pivot.
``forward``
    the closed-loop rollout ``u = u_bar + alpha d + K (x - x_bar)``
    ``= u_bar - L'^-1 (alpha y + Y (x - x_bar))``,
    ``x+ = f(x, u)`` as a ``mapaccum`` returning the new trajectory and its
    merit.  The line search backtracks by calling it again with smaller
    step sizes: a batch of several step sizes in one mapped call was
    measured to cost as much as the same number of single calls (the
    rollout is compute-bound, not call-bound: 6 step sizes cost about 7x one
    rollout for 4 unicycles and 9x for 16), while a full step is accepted in
    most iterations and a backtrack usually stops after one or two halvings.
``constraints``, ``adjoint``
    all stage constraint rows at once; the costates of the dynamics.

That is the ``unrolled`` variant.  In the ``loops`` variant
(``SolverSettings.altro_riccati``, :mod:`~potgame_planner.altro.riccati`)
``backward`` is split: the generated ``expand`` evaluates every stage's
gradient, Hessian blocks and dynamics Jacobians, and the recursion itself is
hand-written C (``riccati.c``) compiled into the same library, with the same
outputs.

The stage cost is ``wP * L(x, u) + wx/2 |x - x_r|^2 + wu/2 |u - u_r|^2 +
sum_i psi_i(c_i)`` with the Powell-Hestenes-Rockafellar terms
``psi = ((max(0, lam + mu c))^2 - lam^2) / (2 mu)`` for an inequality and
``psi = lam c + mu/2 c^2`` for an equality (or an inequality in
"equality mode" ``s = 1``, used by the projection).  ``wP = 1, wx = wu = 0``
is the AL subproblem; ``wP = 0`` with a proximity term is the projection.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Dict

import casadi as ca
import numpy as np

from .riccati import LoopBackward

#: Step sizes the line search tries, in order, after a full step is rejected.
LS_ALPHAS = (0.5, 0.25, 0.1, 0.03, 0.01, 0.002)


def _al_terms(c, lam, mu, s):
    """PHR value ``psi``, multiplier estimate ``lam~`` and active flag per row."""
    t = lam + mu * c
    eq = s > 0.5
    lt = ca.if_else(eq, t, ca.fmax(t, 0))
    act = ca.if_else(eq, 1, t > 0)
    psi = ca.if_else(eq, lam * c + 0.5 * mu * c ** 2,
                     (ca.fmax(t, 0) ** 2 - lam ** 2) / (2 * ca.fmax(mu, 1e-300)))
    return psi, lt, act


def _chol(A, size):
    """Unrolled Cholesky ``A = L L'`` of SX ``A``: rows of ``L`` (lists) and the min pivot."""
    L = [[ca.SX(0)] * size for _ in range(size)]
    pivots = []
    for j in range(size):
        s = A[j, j] - sum((L[j][k] ** 2 for k in range(j)), ca.SX(0))
        pivots.append(s)
        ljj = ca.sqrt(ca.fmax(s, 1e-300))
        L[j][j] = ljj
        for i in range(j + 1, size):
            L[i][j] = (A[i, j] - sum((L[i][k] * L[j][k] for k in range(j)), ca.SX(0))) / ljj
    pmin = pivots[0]
    for p in pivots[1:]:
        pmin = ca.fmin(pmin, p)
    return L, pmin


def _lower_solve(L, rhs, size):
    """``L^-1 rhs`` by forward substitution (``L`` rows as lists, ``rhs`` SX matrix)."""
    ncol = rhs.shape[1]
    Y = [[None] * ncol for _ in range(size)]
    for c in range(ncol):
        for i in range(size):
            Y[i][c] = (rhs[i, c] - sum((L[i][k] * Y[k][c] for k in range(i)), ca.SX(0))) \
                / L[i][i]
    return ca.vertcat(*[ca.horzcat(*row) for row in Y])


def _upper_solve(L, rhs, size):
    """``L'^-1 rhs`` by back substitution."""
    ncol = rhs.shape[1]
    X = [[None] * ncol for _ in range(size)]
    for c in range(ncol):
        for i in reversed(range(size)):
            X[i][c] = (rhs[i, c] - sum((L[k][i] * X[k][c] for k in range(i + 1, size)),
                                       ca.SX(0))) / L[i][i]
    return ca.vertcat(*[ca.horzcat(*row) for row in X])


def _convex_curvature(c, z, lt, deps):
    """``sum_i max(lam~_i, 0) * hess(c_i)`` over the rows with a constant PSD Hessian.

    Gauss-Newton alone misses the curvature of a constraint; for a convex
    quadratic row (``max_speed``: a norm bound; the rod's squared distance as
    an equality under tension) that curvature is positive semidefinite and
    known at build time, and leaving it out lets the model propose steps
    along the constraint that the true merit punishes quadratically (rejected
    full steps, many line searches).  Rows with a varying or indefinite /
    concave Hessian (distances kept *above* a bound) keep the Gauss-Newton
    model, which stays positive semidefinite.
    """
    n = z.numel()
    out = ca.SX.zeros(n, n)
    for i in range(c.numel()):
        Hi = ca.hessian(c[i], z)[0]
        if Hi.nnz() == 0 or any(ca.depends_on(Hi, v) for v in deps):
            continue
        Hn = np.array(ca.DM(ca.evalf(Hi)))
        if np.allclose(Hn, 0.0) or np.linalg.eigvalsh(0.5 * (Hn + Hn.T)).min() < -1e-12:
            continue
        out = out + ca.fmax(lt[i], 0) * ca.DM(Hn)
    return out


def _sym_update(Qxx, Qux, K, n):
    """``Qxx + Qux' K`` for a symmetric result, computing the upper triangle only."""
    M = [[None] * n for _ in range(n)]
    for i in range(n):
        for j in range(i, n):
            v = Qxx[i, j] + ca.dot(Qux[:, i], K[:, j])
            M[i][j] = M[j][i] = v
    return ca.vertcat(*[ca.horzcat(*row) for row in M])


#: Ways to run the Riccati recursion of the backward pass (``SolverSettings.altro_riccati``).
RICCATI_VARIANTS = ("unrolled", "loops")


def function_names(riccati: str = "unrolled") -> Dict[str, str]:
    """Names of the horizon functions of a library, by role, for a Riccati variant.

    ``unrolled``: ``backward`` is one generated function (expansion and
    recursion unrolled into scalar code).  ``loops``: the library holds the
    stage expansions (``expand``) and the recursion is the hand-written loops
    of ``riccati.c`` (:class:`~.riccati.LoopBackward`), compiled into the same
    library.
    """
    first = {"unrolled": ("backward", "altro_backward"),
             "loops": ("expand", "altro_expand")}[riccati]
    return dict([first, ("forward", "altro_forward"), ("constraints", "altro_constraints"),
                 ("adjoint", "altro_adjoint")])


def build_functions(prob, riccati: str = "unrolled") -> Dict[str, ca.Function]:
    """The per-horizon CasADi functions of one problem structure.

    Parameters
    ----------
    prob : AltroProblem
    riccati : {"unrolled", "loops"}
        See :func:`function_names`.

    Returns
    -------
    dict name -> Function
        the roles of :func:`function_names`; argument order as in
        :meth:`Workspace.bind`.
    """
    sym = _stage_symbols(prob)
    stage = _stage_expansion(prob, sym)
    term = _terminal_expansion(prob, sym)
    fstep, fterm = _forward_step(prob, sym, stage, term)
    astep, aterm = _adjoint_step(prob, sym, stage, term)
    h = _horizon_symbols(prob)
    funcs = {"forward": _forward(prob, h, fstep, fterm), "constraints": _constraints(prob, h),
             "adjoint": _adjoint(prob, h, astep, aterm)}
    if riccati == "loops":
        estep, bterm = _expansion_step(prob, sym, stage, term)
        funcs["expand"] = _expand(prob, h, estep, bterm)
    else:
        bstep, bterm = _riccati_step(prob, sym, stage, term)
        funcs["backward"] = _backward(prob, h, bstep, bterm)
    return funcs


def jacobian_patterns(prob):
    """Sparsity of the dynamics Jacobians ``A = df/dx`` (nx x nx), ``B = df/du`` (nx x nu).

    The same expressions :func:`_stage_expansion` differentiates, so the
    nonzeros of ``expand``'s ``Anz``/``Bnz`` rows follow these patterns.
    """
    x, u = ca.SX.sym("x", prob.nx), ca.SX.sym("u", prob.nu)
    fx = prob.f(x, u)
    return ca.jacobian(fx, x).sparsity(), ca.jacobian(fx, u).sparsity()


def _stage_symbols(prob) -> dict:
    """Stage variables ``x (nx)``, ``u (nu)``, ``z = [x; u]``, parameters ``p``,
    multipliers/penalties/modes of the stage (``nc``) and terminal (``n_st``)
    rows, reference ``xr``, ``ur`` and weights ``w = (wP, wx, wu)``."""
    nx, nu, npar, nc, nst = prob.nx, prob.nu, prob.np_stage, prob.nc, prob.n_st
    x, u = ca.SX.sym("x", nx), ca.SX.sym("u", nu)
    p = ca.SX.sym("p", npar)
    lam, mu, s = ca.SX.sym("lam", nc), ca.SX.sym("mu", nc), ca.SX.sym("s", nc)
    lamT, muT, sT = ca.SX.sym("lamT", nst), ca.SX.sym("muT", nst), ca.SX.sym("sT", nst)
    xr, ur = ca.SX.sym("xr", nx), ca.SX.sym("ur", nu)
    w = ca.SX.sym("w", 3)                      # (wP, wx, wu)
    return dict(x=x, u=u, p=p, lam=lam, mu=mu, s=s, lamT=lamT, muT=muT, sT=sT, xr=xr, ur=ur,
                w=w, z=ca.vertcat(x, u))


def _stage_expansion(prob, sym) -> dict:
    """AL stage cost ``ell``, its gradient/Hessian blocks and the dynamics Jacobians."""
    nx = prob.nx
    x, u, p, w, z = sym["x"], sym["u"], sym["p"], sym["w"], sym["z"]
    L = w[0] * prob.stage_cost(x, u, p) + 0.5 * w[1] * ca.sumsqr(x - sym["xr"]) \
        + 0.5 * w[2] * ca.sumsqr(u - sym["ur"])
    c = prob.stage_con(x, u, p)
    psi, lt, act = _al_terms(c, sym["lam"], sym["mu"], sym["s"])
    ell = L + ca.sum1(psi)
    Jc = ca.jacobian(c, z)
    g = ca.gradient(L, z) + ca.mtimes(Jc.T, lt)
    H = ca.hessian(L, z)[0] + ca.mtimes([Jc.T, ca.diag(sym["mu"] * act), Jc]) \
        + _convex_curvature(c, z, lt, [x, u, p])
    fx = prob.f(x, u)
    A, B = ca.jacobian(fx, x), ca.jacobian(fx, u)
    return dict(ell=ell, Jc=Jc, A=A, B=B, gx=g[:nx], gu=g[nx:], Hxx=H[:nx, :nx],
                Huu=H[nx:, nx:], Hux=H[nx:, :nx])


def _terminal_expansion(prob, sym) -> dict:
    """AL terminal cost ``ellT``, its gradient ``gT`` and Hessian ``HT``."""
    x, p, w = sym["x"], sym["p"], sym["w"]
    LT = w[0] * prob.term_cost(x, p) + 0.5 * w[1] * ca.sumsqr(x - sym["xr"])
    cT = prob.term_con(x, p)
    psiT, ltT, actT = _al_terms(cT, sym["lamT"], sym["muT"], sym["sT"])
    ellT = LT + ca.sum1(psiT)
    JT = ca.jacobian(cT, x)
    gT = ca.gradient(LT, x) + ca.mtimes(JT.T, ltT)
    HT = ca.hessian(LT, x)[0] + ca.mtimes([JT.T, ca.diag(sym["muT"] * actT), JT]) \
        + _convex_curvature(cT, x, ltT, [x, p])
    return dict(ellT=ellT, JT=JT, gT=gT, HT=HT)


def _riccati_step(prob, sym, stage, term):
    """One Riccati step (stage k, given ``V_{k+1}``) and the terminal value."""
    nx, nu = prob.nx, prob.nu
    A, B = stage["A"], stage["B"]
    Vx, Vxx, rho = ca.SX.sym("Vx", nx), ca.SX.sym("Vxx", nx, nx), ca.SX.sym("rho")
    Qx = stage["gx"] + ca.mtimes(A.T, Vx)
    Qu = stage["gu"] + ca.mtimes(B.T, Vx)
    VA, VB = ca.mtimes(Vxx, A), ca.mtimes(Vxx, B)
    Qxx = stage["Hxx"] + ca.mtimes(A.T, VA)
    Quu = stage["Huu"] + ca.mtimes(B.T, VB)
    Qux = stage["Hux"] + ca.mtimes(B.T, VA)
    Quu = 0.5 * (Quu + Quu.T)
    # Factored gains: Q_uu + rho I = L L', y = L^-1 Q_u, Y = L^-1 Q_ux, so that
    # d = -L'^-1 y and K = -L'^-1 Y (applied in the rollout, never formed), and
    # V = Q_xx - Y'Y (PSD whenever Q is; upper triangle computed, mirrored),
    # v = Q_x - Y'y.  Forming K would cost another nu^2 nx per stage.
    Lc, pmin = _chol(Quu + rho * ca.SX.eye(nu), nu)
    yY = _lower_solve(Lc, ca.horzcat(Qu, Qux), nu)
    y, Y = yY[:, 0], yY[:, 1:]
    Vx_new = Qx - ca.mtimes(Y.T, y)
    Vxx_new = _sym_update(Qxx, Y, -Y, nx)
    d = _upper_solve(Lc, -y, nu)
    dv = ca.vertcat(-ca.sumsqr(y), ca.dot(d, ca.mtimes(Quu, d)))
    Lmat = ca.vertcat(*[ca.horzcat(*row) for row in Lc])
    stage_args = [sym[k] for k in ("x", "u", "p", "lam", "mu", "s", "xr", "ur", "w")]
    bstep = ca.Function("altro_bstep", [Vx, Vxx] + stage_args + [rho],
                        [Vx_new, Vxx_new, Lmat, Y, y, dv, pmin])
    bterm = ca.Function("altro_bterm", [sym[k] for k in ("x", "p", "lamT", "muT", "sT", "xr",
                                                         "w")], [term["gT"], term["HT"]])
    return bstep, bterm


def _expansion_step(prob, sym, stage, term):
    """The stage expansion the ``loops`` recursion reads, and the terminal value.

    ``altro_estep (x, u, p, lam, mu, s, xr, ur, w) -> (gx, gu, Hxx, Huu, Hxu,
    Anz, Bnz)``: gradient and Hessian blocks of the AL stage cost (dense) and
    the structural nonzeros of ``A``, ``B`` (:func:`jacobian_patterns`).
    """
    A, B = stage["A"], stage["B"]
    stage_args = [sym[k] for k in ("x", "u", "p", "lam", "mu", "s", "xr", "ur", "w")]
    estep = ca.Function("altro_estep", stage_args, [
        stage["gx"], stage["gu"], ca.densify(stage["Hxx"]), ca.densify(stage["Huu"]),
        ca.densify(stage["Hux"].T), ca.vertcat(*A.nonzeros()), ca.vertcat(*B.nonzeros())])
    bterm = ca.Function("altro_bterm", [sym[k] for k in ("x", "p", "lamT", "muT", "sT", "xr",
                                                         "w")],
                        [term["gT"], ca.densify(term["HT"])])
    return estep, bterm


def _forward_step(prob, sym, stage, term):
    """One closed-loop rollout step with its merit, and the terminal merit."""
    nx, nu = prob.nx, prob.nu
    x, u = sym["x"], sym["u"]
    xb, ub = ca.SX.sym("xb", nx), ca.SX.sym("ub", nu)
    Lk, Yk, yk = ca.SX.sym("L", nu, nu), ca.SX.sym("Y", nu, nx), ca.SX.sym("y", nu)
    alpha = ca.SX.sym("alpha")
    Lrows = [[Lk[i, j] for j in range(nu)] for i in range(nu)]
    un = ub - _upper_solve(Lrows, alpha * yk + ca.mtimes(Yk, x - xb), nu)
    ell_un = ca.substitute(stage["ell"], u, un)
    fstep = ca.Function("altro_fstep", [x, xb, ub, Lk, Yk, yk] + [
        sym[k] for k in ("p", "lam", "mu", "s", "xr", "ur", "w")] + [alpha],
        [prob.f(x, un), un, ell_un])
    fterm = ca.Function("altro_fterm", [sym[k] for k in ("x", "p", "lamT", "muT", "sT", "xr",
                                                         "w")], [term["ellT"]])
    return fstep, fterm


def _adjoint_step(prob, sym, stage, term):
    """Costates of the dynamics with given multipliers (``lam~ = lam``)."""
    x, u, p, w, z = sym["x"], sym["u"], sym["p"], sym["w"], sym["z"]
    nx, A, B = prob.nx, stage["A"], stage["B"]
    lamA = ca.SX.sym("lamA", nx)
    g_lam = ca.gradient(w[0] * prob.stage_cost(x, u, p), z) + ca.mtimes(stage["Jc"].T,
                                                                        sym["lam"])
    astep = ca.Function("altro_astep", [lamA, x, u, p, sym["lam"], w],
                        [g_lam[:nx] + ca.mtimes(A.T, lamA), g_lam[nx:] + ca.mtimes(B.T, lamA)])
    gT_lam = ca.gradient(w[0] * prob.term_cost(x, p), x) + ca.mtimes(term["JT"].T, sym["lamT"])
    aterm = ca.Function("altro_aterm", [x, p, sym["lamT"], w], [gT_lam])
    return astep, aterm


def _horizon_symbols(prob) -> dict:
    """Trajectories ``X (nx, T+1)``, ``U (nu, T)`` and the per-solve data
    (``data``, in :meth:`Workspace.bind` order, named ``data_names``)."""
    T, nx, nu, npar, nc, nst = prob.T, prob.nx, prob.nu, prob.np_stage, prob.nc, prob.n_st
    h = {"X": ca.MX.sym("X", nx, T + 1), "U": ca.MX.sym("U", nu, T),
         "P": ca.MX.sym("P", npar, T), "PT": ca.MX.sym("PT", npar)}
    h["Lam"], h["Mu"], h["S"] = (ca.MX.sym("Lam", nc, T), ca.MX.sym("Mu", nc, T),
                                 ca.MX.sym("S", nc, T))
    h["LamT"], h["MuT"], h["ST"] = (ca.MX.sym("LamT", nst), ca.MX.sym("MuT", nst),
                                    ca.MX.sym("ST", nst))
    h["Xr"], h["Ur"] = ca.MX.sym("Xr", nx, T + 1), ca.MX.sym("Ur", nu, T)
    h["W"] = ca.MX.sym("W", 3)
    h["data_names"] = ["P", "PT", "Lam", "Mu", "S", "LamT", "MuT", "ST", "Xr", "Ur", "W"]
    h["data"] = [h[k] for k in h["data_names"]]
    h["rev"] = list(range(T - 1, -1, -1))
    return h


def _backward(prob, h, bstep, bterm) -> ca.Function:
    """The Riccati recursion over the stages in reverse order."""
    T, nx, nu, rev = prob.T, prob.nx, prob.nu, h["rev"]
    X, U, P, PT, Lam, Mu, S = (h[k] for k in ("X", "U", "P", "PT", "Lam", "Mu", "S"))
    LamT, MuT, ST, Xr, Ur, W = (h[k] for k in ("LamT", "MuT", "ST", "Xr", "Ur", "W"))
    Rho = ca.MX.sym("rho")
    gT_, HT_ = bterm(X[:, T], PT, LamT, MuT, ST, Xr[:, T], W)
    bacc = bstep.mapaccum("altro_bacc", T, 2)
    outs = bacc(gT_, HT_, X[:, rev], U[:, rev], P[:, rev], Lam[:, rev], Mu[:, rev],
                S[:, rev], Xr[:, rev], Ur[:, rev], ca.repmat(W, 1, T), ca.repmat(Rho, 1, T))
    Lrev, Yrev, yrev, dvrev, prev = outs[2], outs[3], outs[4], outs[5], outs[6]
    lcols = [kk * nu + j for kk in rev for j in range(nu)]
    ycols = [kk * nx + j for kk in rev for j in range(nx)]
    return ca.Function(
        "altro_backward", [X, U] + h["data"] + [Rho],
        [ca.densify(Lrev[:, lcols]), ca.densify(Yrev[:, ycols]), ca.densify(yrev[:, rev]),
         ca.densify(ca.sum2(dvrev)), ca.densify(ca.mmin(prev))],
        ["X", "U"] + h["data_names"] + ["rho"], ["L", "Y", "y", "dV", "pmin"])


def _expand(prob, h, estep, bterm) -> ca.Function:
    """Every stage's expansion (stages side by side, in stage order) and the terminal one."""
    T = prob.T
    X, U, P, PT, Lam, Mu, S = (h[k] for k in ("X", "U", "P", "PT", "Lam", "Mu", "S"))
    LamT, MuT, ST, Xr, Ur, W = (h[k] for k in ("LamT", "MuT", "ST", "Xr", "Ur", "W"))
    emap = estep.map("altro_emap", "serial", T, [8], [])
    outs = emap(X[:, :T], U, P, Lam, Mu, S, Xr[:, :T], Ur, W)
    gT_, HT_ = bterm(X[:, T], PT, LamT, MuT, ST, Xr[:, T], W)
    names = ["gx", "gu", "Hxx", "Huu", "Hxu", "Anz", "Bnz", "gT", "HT"]
    return ca.Function("altro_expand", [X, U] + h["data"],
                       [ca.densify(o) for o in list(outs) + [gT_, HT_]],
                       ["X", "U"] + h["data_names"], names)


def _forward(prob, h, fstep, fterm) -> ca.Function:
    """The closed-loop rollout from ``x0`` and its merit."""
    T, nx, nu = prob.T, prob.nx, prob.nu
    X, U, P, PT, Lam, Mu, S = (h[k] for k in ("X", "U", "P", "PT", "Lam", "Mu", "S"))
    LamT, MuT, ST, Xr, Ur, W = (h[k] for k in ("LamT", "MuT", "ST", "Xr", "Ur", "W"))
    x0 = ca.MX.sym("x0", nx)
    Lall, Yall = ca.MX.sym("L", nu, nu * T), ca.MX.sym("Y", nu, nx * T)
    yall, Al = ca.MX.sym("y", nu, T), ca.MX.sym("alpha")
    facc = fstep.mapaccum("altro_facc", T, 1)
    xs, us_, ells = facc(x0, X[:, :T], U, Lall, Yall, yall, P, Lam, Mu, S, Xr[:, :T], Ur,
                         ca.repmat(W, 1, T), ca.repmat(Al, 1, T))
    Xn = ca.horzcat(x0, xs)
    Jn = ca.sum2(ells) + fterm(xs[:, T - 1], PT, LamT, MuT, ST, Xr[:, T], W)
    fargs = [x0, X, U, Lall, Yall, yall] + h["data"] + [Al]
    fnames = ["x0", "X", "U", "L", "Y", "y"] + h["data_names"] + ["alpha"]
    return ca.Function("altro_forward", fargs,
                       [ca.densify(Xn), ca.densify(us_), ca.densify(Jn)], fnames,
                       ["Xn", "Un", "J"])


def _constraints(prob, h) -> ca.Function:
    """Every stage and terminal constraint row at once."""
    T, X, U, P, PT = prob.T, h["X"], h["U"], h["P"], h["PT"]
    cmap = prob.stage_con.map(T)
    return ca.Function("altro_constraints", [X, U, P, PT],
                       [ca.densify(cmap(X[:, :T], U, P)),
                        ca.densify(prob.term_con(X[:, T], PT))],
                       ["X", "U", "P", "PT"], ["C", "CT"])


def _adjoint(prob, h, astep, aterm) -> ca.Function:
    """The costates of the dynamics (one backward sweep with given multipliers)."""
    T, rev = prob.T, h["rev"]
    X, U, P, PT, Lam, LamT, W = (h[k] for k in ("X", "U", "P", "PT", "Lam", "LamT", "W"))
    aacc = astep.mapaccum("altro_aacc", T, 1)
    lamT_ = aterm(X[:, T], PT, LamT, W)
    lams, gus = aacc(lamT_, X[:, rev], U[:, rev], P[:, rev], Lam[:, rev], ca.repmat(W, 1, T))
    costates = ca.horzcat(lams[:, rev], lamT_)            # lambda_0 .. lambda_T
    return ca.Function("altro_adjoint", [X, U, P, PT, Lam, LamT, W],
                       [ca.densify(costates), ca.densify(gus[:, rev])],
                       ["X", "U", "P", "PT", "Lam", "LamT", "W"], ["costate", "Gu"])


class Bound:
    """A CasADi function bound to NumPy arrays through its zero-copy buffer API.

    Converting NumPy arrays to ``DM`` and back costs tens of microseconds per
    argument, more than the compiled functions themselves; binding each
    argument once to a Fortran-ordered array and calling the evaluator
    avoids all of it.  Arrays are shared between functions (the backward
    pass writes ``K``, the forward pass reads the same memory).

    Parameters
    ----------
    f : Function
    ins, outs : list of ndarray
        Fortran-contiguous float arrays with the function's input/output sizes.
    """

    def __init__(self, f: ca.Function, ins, outs):
        self.f = f
        self._keep = (ins, outs)
        self.buf, self.ev = f.buffer()
        for i, a in enumerate(ins):
            self.buf.set_arg(i, _view(a, f.nnz_in(i), f"{f.name()} input {f.name_in(i)}"))
        for i, a in enumerate(outs):
            self.buf.set_res(i, _view(a, f.nnz_out(i), f"{f.name()} output {f.name_out(i)}"))

    def __call__(self):
        self.ev()


class Workspace:
    """Every array the solver functions read or write, allocated once.

    Shapes (CasADi's column-major layout, hence Fortran order):
    ``x0 (nx,)``, ``X (nx, T+1)``, ``U (nu, T)``, ``P (np, T)``, ``PT (np,)``,
    ``Lam, Mu, S (nc, T)``, ``LamT, MuT, ST (n_st,)``, ``Xr (nx, T+1)``,
    ``Ur (nu, T)``, ``W (3,)`` (weights wP, wx, wu), ``rho, alpha (1,)``,
    the factored gains ``L (nu, nu T)`` (Cholesky factors of ``Q_uu + rho I``),
    ``Y (nu, nx T)``, ``y (nu, T)`` (``K = -L'^-1 Y``, ``d = -L'^-1 y``),
    ``dV (2,)``, ``pmin (1,)``, forward
    outputs ``Xn, Un, Jn``, constraint values ``C (nc, T)``,
    ``CT (n_st,)``, costates ``costate (nx, T+1)`` and ``Gu (nu, T)``.
    With ``riccati="loops"`` also the stage expansions ``altro_expand``
    writes: ``gx (nx, T)``, ``gu (nu, T)``, ``Hxx (nx, nx T)``, ``Huu (nu,
    nu T)``, ``Hxu (nx, nu T)``, ``Anz (nnz(A), T)``, ``Bnz (nnz(B), T)``,
    ``gT (nx,)``, ``HT (nx, nx)``.
    """

    def __init__(self, prob, riccati: str = "unrolled"):
        T, nx, nu, npar = prob.T, prob.nx, prob.nu, prob.np_stage
        nc, nst = prob.nc, prob.n_st
        z = lambda *shape: np.zeros(shape, order="F")
        self.x0, self.X, self.U = z(nx), z(nx, T + 1), z(nu, T)
        self.P, self.PT = z(npar, T), z(npar)
        self.Lam, self.Mu, self.S = z(nc, T), z(nc, T), z(nc, T)
        self.LamT, self.MuT, self.ST = z(nst), z(nst), z(nst)
        self.Xr, self.Ur, self.W = z(nx, T + 1), z(nu, T), z(3)
        self.rho, self.alpha = z(1), z(1)
        self.L, self.Y, self.y = z(nu, nu * T), z(nu, nx * T), z(nu, T)
        self.dV, self.pmin = z(2), z(1)
        self.Xn, self.Un, self.Jn = z(nx, T + 1), z(nu, T), z(1)
        self.C, self.CT = z(nc, T), z(nst)
        self.costate, self.Gu = z(nx, T + 1), z(nu, T)
        self.riccati = riccati
        if riccati == "loops":
            self.patterns = pa, pb = jacobian_patterns(prob)
            self.gx, self.gu = z(nx, T), z(nu, T)
            self.Hxx, self.Huu, self.Hxu = z(nx, nx * T), z(nu, nu * T), z(nx, nu * T)
            self.Anz, self.Bnz = z(pa.nnz(), T), z(pb.nnz(), T)
            self.gT, self.HT = z(nx), z(nx, nx)

    def data(self):
        return [self.P, self.PT, self.Lam, self.Mu, self.S, self.LamT, self.MuT, self.ST,
                self.Xr, self.Ur, self.W]

    def bind(self, funcs: Dict[str, ca.Function], library=None) -> Dict[str, "Bound"]:
        """Bind the solver functions to this workspace's arrays.

        ``funcs`` of the ``loops`` variant (an ``expand`` role) also need the
        compiled ``library`` holding the recursion; its ``backward`` is then a
        :class:`~.riccati.LoopBackward`.
        """
        d = self.data()
        if "expand" in funcs:
            if self.riccati != "loops" or library is None:
                raise RuntimeError("ALTRO: a loops library needs a loops workspace and the "
                                   "library path")
            expand = Bound(funcs["expand"], [self.X, self.U] + d,
                           [self.gx, self.gu, self.Hxx, self.Huu, self.Hxu, self.Anz,
                            self.Bnz, self.gT, self.HT])
            backward = LoopBackward(expand, library, self)
        else:
            backward = Bound(funcs["backward"], [self.X, self.U] + d + [self.rho],
                             [self.L, self.Y, self.y, self.dV, self.pmin])
        return {
            "backward": backward,
            "forward": Bound(funcs["forward"],
                             [self.x0, self.X, self.U, self.L, self.Y, self.y] + d
                             + [self.alpha], [self.Xn, self.Un, self.Jn]),
            "constraints": Bound(funcs["constraints"], [self.X, self.U, self.P, self.PT],
                                 [self.C, self.CT]),
            "adjoint": Bound(funcs["adjoint"],
                             [self.X, self.U, self.P, self.PT, self.Lam, self.LamT, self.W],
                             [self.costate, self.Gu]),
        }


def _view(a: np.ndarray, size: int, label: str):
    if a.dtype != np.float64 or not a.flags.f_contiguous or a.size != size:
        raise RuntimeError(f"ALTRO buffer mismatch for {label}: {a.shape} {a.dtype}")
    return memoryview(a.reshape(-1, order="F"))


@dataclass
class IlqrResult:
    """Outcome of one inner iLQR solve.

    Attributes
    ----------
    J : float
        Merit (augmented Lagrangian) at the returned trajectory.
    iterations : int
        Backward passes done.
    converged : bool
    failed : bool
        Regularisation exhausted (no descent step found).
    """

    J: float
    iterations: int
    converged: bool
    failed: bool


def ilqr(ws, fns, J: float, tol: float, max_iter: int, rho_min: float = 1e-8,
         rho_max: float = 1e8, deadline: float | None = None, trace=None) -> IlqrResult:
    """Minimise the merit defined by the workspace data by iLQR.

    Parameters
    ----------
    ws : Workspace
        ``ws.X (nx, T+1)``, ``ws.U (nu, T)`` hold a rollout from ``ws.x0``
        whose merit is ``J``; they are updated in place.
    fns : dict name -> Bound
    J : float
    tol : float
        Stop when the predicted decrease of a full step is at most
        ``tol * (1 + |J|)``.
    max_iter : int
        Backward-pass budget.
    rho_min, rho_max : float
        Regularisation range of ``Q_uu + rho I``.
    deadline : float, optional
        ``time.perf_counter()`` value after which to stop.
    trace : callable, optional
        Called once per iteration as ``trace(it, J, expected, J_full, alpha,
        rho)`` (``alpha`` 0 when no step was accepted), for diagnostics.
    """
    rho = 0.0
    it = 0
    while it < max_iter:
        if deadline is not None and time.perf_counter() > deadline:
            return IlqrResult(J, it, False, False)
        ws.rho[0] = rho
        fns["backward"]()
        it += 1
        if not ws.pmin[0] > 1e-12 or not np.isfinite(ws.dV).all():
            rho = max(rho_min, 10 * rho)
            if rho > rho_max:
                return IlqrResult(J, it, False, True)
            continue
        dv1, dv2 = float(ws.dV[0]), float(ws.dV[1])
        expected = -(dv1 + 0.5 * dv2)
        thresh = tol * (1.0 + abs(J))
        if expected <= thresh:
            return IlqrResult(J, it, True, False)
        ws.alpha[0] = 1.0
        fns["forward"]()
        Jn = Jfull = float(ws.Jn[0])
        full = bool(np.isfinite(Jn) and J - Jn >= 1e-4 * expected)
        if full:
            ws.X[...] = ws.Xn
            ws.U[...] = ws.Un
        else:
            found = False
            for a in LS_ALPHAS:
                ws.alpha[0] = a
                fns["forward"]()
                Ja = float(ws.Jn[0])
                exp_a = -(a * dv1 + 0.5 * a * a * dv2)
                if np.isfinite(Ja) and J - Ja >= 1e-4 * exp_a:
                    ws.X[...] = ws.Xn
                    ws.U[...] = ws.Un
                    Jn, found = Ja, True
                    break
            if not found:
                if trace is not None:
                    trace(it, J, expected, Jfull, 0.0, rho)
                rho = max(rho_min, 10 * rho)
                if rho > rho_max:
                    return IlqrResult(J, it, False, True)
                continue
        dJ = J - Jn
        if trace is not None:
            trace(it, J, expected, Jfull, 1.0 if full else a, rho)
        J = Jn
        rho = rho / 10 if rho > rho_min else 0.0
        if full and dJ <= thresh:
            return IlqrResult(J, it, True, False)
    return IlqrResult(J, it, False, False)
