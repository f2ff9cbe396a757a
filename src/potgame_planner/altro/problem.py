"""Stage functions of a :class:`~potgame_planner.ocp.TrajectoryOCP` for ALTRO.

iLQR works on *stage* functions, not on the stacked NLP: the dynamics of the
free agents ``x_{k+1} = f(x_k, u_k)``, the summed running cost ``L(x_k, u_k)``
and terminal cost ``S(x_T)``, and two stacks of constraint rows

* input-stage rows ``c_in(x_k, u_k)`` at steps ``0..T-1``: finite input box
  bounds (``lo - u <= 0`` and ``u - hi <= 0``) and every input constraint
  (e.g. ``max_speed``);
* state-stage rows ``c_st(x_k)`` at steps ``1..T``: finite state box bounds and
  every state constraint (pairwise distances, rod, cylinder clearance, ...).

Sign convention as everywhere in potgame: ``g <= 0`` and ``h = 0``.

Run-time data of stage ``k`` is one parameter column ``p_k`` of
:attr:`AltroProblem.np_stage` entries::

    p_k = [goal (n), xfix_k (n_fix), ufix_k (m_fix), ulo (m_f), uhi (m_f)]

(the joint goal, the fixed agents' state and input at step ``k`` -- only for
best-response problems -- and the free agents' input box of this solve; the
terminal column has zeros in the input slots).  :class:`AltroProblem` also
knows where each row lives in the TrajectoryOCP's ``lam_g``/``lam_x`` so that
multipliers travel between the two layouts.
"""
from __future__ import annotations

from typing import List

import casadi as ca
import numpy as np

from ..constraints import INPUT, STATE, max_speed_caps

#: Replaces an infinite bound value inside the parameter vector.
BIG = 1e20


class AltroProblem:
    """Symbolic stage functions and index maps of one TrajectoryOCP.

    Parameters
    ----------
    ocp : TrajectoryOCP
        Provides the game, the free/fixed split, the potential and the NLP
        layout (``_x_idx``, ``_u_idx``, ``_stage_of_row``, ``_lbx``/``_ubx``).

    Attributes
    ----------
    T, nx, nu : int
        Horizon and the free agents' joint state / input sizes.
    np_stage : int
        Length of one stage parameter column ``p_k``.
    n_in, n_st : int
        Number of input-stage and state-stage constraint rows; a stage has
        ``nc = n_in + n_st`` rows (``c = [c_in; c_st]``), the terminal stage
        ``n_st``.
    eq_stage, eq_term : ndarray of bool (nc,), (n_st,)
        Which rows are equalities.
    f : Function ``(x, u) -> x_next``
    stage_cost : Function ``(x, u, p) -> L``
    term_cost : Function ``(x, p) -> S``
    stage_con : Function ``(x, u, p) -> c (nc,)``
    term_con : Function ``(x, p) -> c (n_st,)``
    """

    def __init__(self, ocp):
        game = ocp.game
        self.ocp = ocp
        self.T = T = game.horizon
        agents = {a.name: a for a in game.agents}
        self.free, self.fixed = ocp.free, ocp.fixed
        n, m = game.state_dim, game.input_dim
        self.nx, self.nu = nx, nu = ocp._nf, ocp._mf
        self.n_fix, self.m_fix = n - nx, m - nu
        self.n_goal = n

        x = ca.SX.sym("x", nx)
        u = ca.SX.sym("u", nu)
        goal = ca.SX.sym("goal", n)
        xfix = ca.SX.sym("xfix", self.n_fix)
        ufix = ca.SX.sym("ufix", self.m_fix)
        ulo = ca.SX.sym("ulo", nu)
        uhi = ca.SX.sym("uhi", nu)
        p = ca.vertcat(goal, xfix, ufix, ulo, uhi)
        self.np_stage = p.numel()
        self._p_slices = {"goal": slice(0, n), "xfix": slice(n, n + self.n_fix),
                          "ufix": slice(n + self.n_fix, n + self.n_fix + self.m_fix),
                          "ulo": slice(n + self.n_fix + self.m_fix,
                                       n + self.n_fix + self.m_fix + nu),
                          "uhi": slice(n + self.n_fix + self.m_fix + nu, self.np_stage)}

        xj, uj = ocp.joint_vector(x, xfix, "state"), ocp.joint_vector(u, ufix, "input")
        xs, us = ocp._free_slices(agents)
        nxt = ca.vertcat(*[agents[a].dynamics.step(x[xs[a]], u[us[a]], game.dt)
                           for a in self.free])
        self.f = ca.Function("altro_f", [x, u], [nxt], ["x", "u"], ["x_next"])

        L = sum((ocp.potential.agent_running[a](xj, uj, goal) for a in self.free), ca.SX(0))
        S = sum((ocp.potential.agent_terminal[a](xj, goal) for a in self.free), ca.SX(0))
        self.stage_cost = ca.Function("altro_L", [x, u, p], [L])
        self.term_cost = ca.Function("altro_S", [x, p], [S])

        # ---- constraint rows (same constraint list and order as TrajectoryOCP)
        cons = game.constraints_of(self.free)
        in_cons = [c for c in cons if c.stage == INPUT]
        st_cons = [c for c in cons if c.stage == STATE]
        ulo_b = np.concatenate([agents[a].input_bounds()[0] for a in self.free])
        uhi_b = np.concatenate([agents[a].input_bounds()[1] for a in self.free])
        xlo_b = np.concatenate([agents[a].state_bounds()[0] for a in self.free])
        xhi_b = np.concatenate([agents[a].state_bounds()[1] for a in self.free])
        # Box bounds implied by a max_speed row get no row (see max_speed_caps).
        cap = max_speed_caps(in_cons, [agents[a] for a in self.free])
        self.u_speed_cap = cap
        self.u_lo_rows = np.flatnonzero(np.isfinite(ulo_b) & ~(ulo_b <= -cap))
        self.u_hi_rows = np.flatnonzero(np.isfinite(uhi_b) & ~(uhi_b >= cap))
        self.x_lo_rows = np.flatnonzero(np.isfinite(xlo_b))
        self.x_hi_rows = np.flatnonzero(np.isfinite(xhi_b))

        c_in: List[ca.SX] = [ulo[self.u_lo_rows] - u[self.u_lo_rows],
                             u[self.u_hi_rows] - uhi[self.u_hi_rows]]
        eq_in = [False] * (len(self.u_lo_rows) + len(self.u_hi_rows))
        self.n_in_bounds = len(eq_in)
        sx, su = game.split_state(xj), game.split_input(uj)
        for c in in_cons:
            e = ca.vec(c.expr(sx, su))
            c_in.append(e)
            eq_in += [c.equality] * e.numel()
        c_st: List[ca.SX] = [ca.DM(xlo_b[self.x_lo_rows]) - x[self.x_lo_rows],
                             x[self.x_hi_rows] - ca.DM(xhi_b[self.x_hi_rows])]
        eq_st = [False] * (len(self.x_lo_rows) + len(self.x_hi_rows))
        self.n_st_bounds = len(eq_st)
        for c in st_cons:
            e = ca.vec(c.expr(sx, None))
            c_st.append(e)
            eq_st += [c.equality] * e.numel()
        cin, cst = ca.vertcat(*c_in), ca.vertcat(*c_st)
        self.n_in, self.n_st = cin.numel(), cst.numel()
        self.nc = self.n_in + self.n_st
        self.eq_stage = np.array(eq_in + eq_st, dtype=bool)
        self.eq_term = np.array(eq_st, dtype=bool)
        self.stage_con = ca.Function("altro_c", [x, u, p], [ca.vertcat(cin, cst)])
        self.term_con = ca.Function("altro_cT", [x, p], [cst])
        self._index_maps()

    # ------------------------------------------------------------ layouts
    def _index_maps(self):
        """Where stage rows and trajectory entries sit in the NLP vectors."""
        ocp, T, nx = self.ocp, self.T, self.nx
        self.w_x = np.hstack([ocp._x_idx[a] for a in self.free])     # (T+1, nx)
        self.w_u = np.hstack([ocp._u_idx[a] for a in self.free])     # (T, nu)
        rows = ocp._stage_of_row
        n_in_g = self.n_in - self.n_in_bounds        # TrajectoryOCP g rows (no bounds)
        n_st_g = self.n_st - self.n_st_bounds
        self.g_dyn = np.zeros((T, nx), dtype=int)
        self.g_in = np.zeros((T, n_in_g), dtype=int)
        self.g_st = np.zeros((T + 1, n_st_g), dtype=int)
        for k in range(T + 1):
            idx = np.flatnonzero(rows == k)
            pos = 0
            if k < T:
                self.g_dyn[k] = idx[pos:pos + nx]
                pos += nx
            if k == 0:
                self.g_x0 = idx[pos:pos + nx]
                pos += nx
            if k < T:
                self.g_in[k] = idx[pos:pos + n_in_g]
                pos += n_in_g
            if k >= 1:
                self.g_st[k] = idx[pos:pos + n_st_g]
                pos += n_st_g
            if pos != idx.size:
                raise RuntimeError("ALTRO: TrajectoryOCP constraint layout not understood "
                                   f"at stage {k} ({idx.size} rows, expected {pos})")
        self.ng = rows.size
        self.nw = ocp._nw

    def stage_params(self, p_nlp: np.ndarray, ulo: np.ndarray, uhi: np.ndarray):
        """Stage parameter columns from the NLP parameter vector.

        Parameters
        ----------
        p_nlp : ndarray (np,)
            ``TrajectoryOCP.params(...)``: ``[x0, goal, vec(Xfix), vec(Ufix)]``.
        ulo, uhi : ndarray (T, nu)
            The free agents' input box of this solve (``+-inf`` allowed).

        Returns
        -------
        x0 : ndarray (nx,)
            The free agents' initial state.
        P : ndarray (np_stage, T)
            Parameter columns of the stages ``0..T-1``.
        PT : ndarray (np_stage,)
            Parameter column of the terminal stage.
        """
        T, n = self.T, self.n_goal
        game = self.ocp.game
        x0_joint = p_nlp[:n]
        goal = p_nlp[n:2 * n]
        sl = game.state_slices()
        x0 = np.concatenate([x0_joint[sl[a]] for a in self.free])
        off = 2 * n
        Xfix = p_nlp[off:off + self.n_fix * (T + 1)].reshape(self.n_fix, T + 1, order="F")
        off += self.n_fix * (T + 1)
        Ufix = p_nlp[off:off + self.m_fix * T].reshape(self.m_fix, T, order="F")
        P = np.zeros((self.np_stage, T + 1))
        s = self._p_slices
        P[s["goal"]] = goal[:, None]
        P[s["xfix"]] = Xfix
        P[s["ufix"], :T] = Ufix
        P[s["ulo"], :T] = np.clip(ulo.T, -BIG, BIG)
        P[s["uhi"], :T] = np.clip(uhi.T, -BIG, BIG)
        return x0, P[:, :T], P[:, T]

    def input_box(self, lbx: np.ndarray, ubx: np.ndarray):
        """The free inputs' box ``(lo, hi)``, arrays (T, nu), from NLP bounds.

        Raises ValueError if a bound is finite where ALTRO has no constraint
        row for it: the agent's own bound is infinite, or implied by a
        ``max_speed`` constraint and the per-solve bound is tighter than it.
        """
        lo, hi = lbx[self.w_u], ubx[self.w_u]
        cap = self.u_speed_cap
        for arr, rows, label, implied in ((lo, self.u_lo_rows, "lower", lo <= -cap),
                                          (hi, self.u_hi_rows, "upper", hi >= cap)):
            need = np.isfinite(arr) & ~implied
            extra = np.setdiff1d(np.flatnonzero(need.any(axis=0)), rows)
            if extra.size:
                raise ValueError(f"altro: input_bounds sets a finite {label} bound on input "
                                 f"component(s) {extra.tolist()} that has no constraint row "
                                 f"(its own bound is infinite or implied by max_speed); give "
                                 f"the agent that bound in the game")
        return lo, hi

    # ------------------------------------------------------ multipliers
    def to_nlp_duals(self, lam_stage: np.ndarray, lam_term: np.ndarray, nu_dyn: np.ndarray):
        """ALTRO multipliers -> ``(lam_g (ng,), lam_x (nw,))`` (CasADi convention).

        Parameters
        ----------
        lam_stage : ndarray (nc, T)
            Multipliers of the stage rows (state-stage rows of stage 0 unused).
        lam_term : ndarray (n_st,)
        nu_dyn : ndarray (nx, T+1)
            Multipliers of ``x_0 - x0`` (column 0) and of ``x_{k+1} - f(x_k, u_k)``
            (column k+1).
        """
        T, nib, nsb = self.T, self.n_in_bounds, self.n_st_bounds
        lam_g = np.zeros(self.ng)
        lam_x = np.zeros(self.nw)
        lam_g[self.g_x0] = nu_dyn[:, 0]
        lam_g[self.g_dyn] = nu_dyn[:, 1:].T
        n_lo = len(self.u_lo_rows)
        lam_in = lam_stage[:self.n_in]
        lam_g[self.g_in] = lam_in[nib:].T
        lam_x[self.w_u[:, self.u_lo_rows]] -= lam_in[:n_lo].T
        lam_x[self.w_u[:, self.u_hi_rows]] += lam_in[n_lo:nib].T
        lam_st = np.hstack([lam_stage[self.n_in:], lam_term[:, None]])   # (n_st, T+1)
        lam_g[self.g_st[1:]] = lam_st[nsb:, 1:].T
        n_xlo = len(self.x_lo_rows)
        lam_x[self.w_x[1:][:, self.x_lo_rows]] -= lam_st[:n_xlo, 1:].T
        lam_x[self.w_x[1:][:, self.x_hi_rows]] += lam_st[n_xlo:nsb, 1:].T
        return lam_g, lam_x

    def from_nlp_duals(self, lam_g: np.ndarray, lam_x: np.ndarray):
        """``(lam_g, lam_x)`` -> ALTRO multipliers ``(lam_stage (nc, T), lam_term (n_st,))``.

        Inequality multipliers are clipped at 0 (CasADi's sign of a bound
        multiplier tells which side is active).
        """
        T, nib, nsb = self.T, self.n_in_bounds, self.n_st_bounds
        lam_stage = np.zeros((self.nc, T))
        lam_st = np.zeros((self.n_st, T + 1))
        lu = lam_x[self.w_u].T                                            # (nu, T)
        lam_stage[:len(self.u_lo_rows)] = np.maximum(-lu[self.u_lo_rows], 0)
        lam_stage[len(self.u_lo_rows):nib] = np.maximum(lu[self.u_hi_rows], 0)
        lam_stage[nib:self.n_in] = lam_g[self.g_in].T
        lx = lam_x[self.w_x[1:]].T                                        # (nx, T)
        n_xlo = len(self.x_lo_rows)
        lam_st[:n_xlo, 1:] = np.maximum(-lx[self.x_lo_rows], 0)
        lam_st[n_xlo:nsb, 1:] = np.maximum(lx[self.x_hi_rows], 0)
        lam_st[nsb:, 1:] = lam_g[self.g_st[1:]].T
        lam_stage[self.n_in:] = lam_st[:, :T]
        lam_term = lam_st[:, T]
        eq = np.hstack([self.eq_stage[:, None]] * T)
        lam_stage = np.where(eq, lam_stage, np.maximum(lam_stage, 0))
        lam_term = np.where(self.eq_term, lam_term, np.maximum(lam_term, 0))
        return lam_stage, lam_term

    def pack(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        """Trajectories ``X (nx, T+1)``, ``U (nu, T)`` -> NLP vector ``w (nw,)``."""
        w = np.zeros(self.nw)
        w[self.w_x] = X.T
        w[self.w_u] = U.T
        return w

    def unpack(self, w: np.ndarray):
        """NLP vector ``w`` -> ``X (nx, T+1)``, ``U (nu, T)``."""
        w = np.asarray(w, float).reshape(-1)
        return w[self.w_x].T.copy(), w[self.w_u].T.copy()
