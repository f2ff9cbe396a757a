"""The equilibrium certificate: is a joint solution a generalized Nash equilibrium?

Two checks, reported separately (a KKT point of the potential OCP can be a
merely *local* equilibrium):

1. **Own KKT residual** of each agent: the Lagrangian gradient over agent
   ``i``'s variables with the shared multipliers of the joint solve.  Theorem 2
   guarantees it is ~0 at any KKT point of the potential OCP.
2. **Best-response gap**: with every other agent's trajectory fixed, solve
   agent ``i``'s own constrained OCP (its cost, its dynamics and bounds, every
   constraint that involves it, the others as constants) and report
   ``nash_gap_i = J_i(solution) - J_i(best response)``.  At a GNE no agent can
   improve, so the gap is ~0 up to solver tolerance.

The candidate is a feasible point of every best-response problem, so the
first start of each best response is the candidate itself (IPOPT, whatever
backend the joint solve used: an interior-point method from a feasible start
is reliable on these single-agent problems); a second, fresh start (the
default initial guess) catches improving deviations far from the candidate.
The better feasible result is kept, and each agent's record says which start
won and why the other was not kept.  A negative gap (every start ended
*above* the candidate's cost: the solver left the candidate for a worse local
point) is explained in the agent's note; when the candidate start itself
failed, nothing explored the candidate's neighbourhood, and the certificate
is "inconclusive": not certified, with that reason.

Because ``P - J_i`` does not depend on agent ``i``'s variables, an improving
best response lowers the potential by exactly the gap; :func:`solve_certified`
uses that to restart the joint solve from the improved point.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Dict, List, Mapping

import numpy as np

from .game import Game
from .initial_guess import straight_bowed_guess
from .ocp import PotentialOCP, TrajectoryOCP
from .settings import SolverSettings
from .solution import Solution

#: The starts of every best response, in the order they are tried.
STARTS = ("candidate", "fresh")


@dataclass
class Attempt:
    """One best-response solve of one agent from one start.

    Attributes
    ----------
    start : str
        ``"candidate"`` (the candidate's own trajectory) or ``"fresh"`` (the
        default initial guess).
    status : str
        The solve's status (``"solved"`` or a failure word).
    cost : float
        The agent's cost ``J_i`` at the returned point (meaningful only when
        ``status == "solved"``).
    iterations : int
    time_s : float
        Wall time of the solve (s).
    """

    start: str
    status: str
    cost: float
    iterations: int
    time_s: float

    @property
    def success(self) -> bool:
        return self.status == "solved" and bool(np.isfinite(self.cost))

    def describe(self) -> str:
        if self.success:
            return f"{self.start} start {self.cost:.6g}"
        return f"{self.start} start {self.status} after {self.iterations} it."


@dataclass
class Certificate:
    """Result of :meth:`EquilibriumCertifier.certify`.

    Attributes
    ----------
    nash_gap_per_agent : dict name -> float or None
        ``J_i(solution) - J_i(best response)``; ``None`` if agent ``i``'s
        best-response solve failed from every start.  Negative when the kept
        best response ended above the candidate's cost (see
        ``note_per_agent``).
    best_response_cost_per_agent : dict name -> float or None
    nash_gap : float
        ``max_i gap_i / max(1, |J_i|)`` (``inf`` if any best response failed
        from every start or the candidate is not finite).
    kkt_residual_per_agent : dict name -> float
        Own stationarity residual with the joint multipliers (inf-norm).
    tol : float
        Relative gap tolerance for ``certified``.
    certified : bool
        The candidate is feasible (its solve succeeded and it satisfies every
        best-response problem's constraints), every best response solved
        from at least one start, every relative gap is at most ``tol``, and
        no agent's gap is below ``-tol`` with a failed candidate start
        (inconclusive).
    best_responses : dict name -> Solution
        The kept best response of each agent whose best response solved.
    reason : str
        Why the certificate does not hold (``""`` when certified).
    start_per_agent : dict name -> str or None
        The start whose best response was kept (``None``: all failed).
    note_per_agent : dict name -> str
        Every start's outcome, and why the one not kept lost (or failed).
    attempts_per_agent : dict name -> list of Attempt
    time_s : float
        Wall time of the whole certification (s).
    """

    nash_gap_per_agent: Dict[str, float | None]
    best_response_cost_per_agent: Dict[str, float | None]
    nash_gap: float
    kkt_residual_per_agent: Dict[str, float]
    tol: float
    certified: bool
    best_responses: Dict[str, Solution]
    reason: str = ""
    start_per_agent: Dict[str, str | None] = field(default_factory=dict)
    note_per_agent: Dict[str, str] = field(default_factory=dict)
    attempts_per_agent: Dict[str, List[Attempt]] = field(default_factory=dict)
    time_s: float = 0.0

    def to_dict(self) -> dict:
        return {"nash_gap_per_agent": self.nash_gap_per_agent,
                "best_response_cost_per_agent": self.best_response_cost_per_agent,
                "nash_gap": self.nash_gap if np.isfinite(self.nash_gap) else None,
                "kkt_residual_per_agent": self.kkt_residual_per_agent,
                "certified": self.certified, "certificate_tol": self.tol,
                "certificate_reason": self.reason,
                "best_response_start_per_agent": self.start_per_agent,
                "best_response_note_per_agent": self.note_per_agent,
                "certification_time_s": self.time_s}

    def summary(self) -> str:
        parts = []
        for n, gap in self.nash_gap_per_agent.items():
            g = "failed" if gap is None else f"{gap:+.2e}"
            kkt = self.kkt_residual_per_agent.get(n, float("nan"))
            start = self.start_per_agent.get(n)
            parts.append(f"{n} gap {g} kkt {kkt:.1e}" + (f" ({start})" if start else ""))
        verdict = "certified GNE" if self.certified else f"NOT certified ({self.reason})"
        lines = [f"{verdict}: nash_gap {self.nash_gap:.2e} (tol {self.tol:g}), "
                 f"{self.time_s:.2f} s; " + "; ".join(parts)]
        # Say why wherever a start failed or the kept best response did not improve.
        for n, gap in self.nash_gap_per_agent.items():
            failed_start = not all(a.success for a in self.attempts_per_agent.get(n, ()))
            worse = gap is not None and gap < -self.tol * max(
                1.0, abs(gap + self.best_response_cost_per_agent[n]))
            if gap is None or worse or failed_start:
                lines.append(f"  {n}: {self.note_per_agent.get(n, '')}")
        return "\n".join(lines)


def best_response_settings(settings: SolverSettings | None = None) -> SolverSettings:
    """The settings of every best-response solve: IPOPT at tolerance <= 1e-8.

    Caps (iterations, wall time) and the feasibility tolerance come from
    ``settings``; the backend is IPOPT whatever ``settings`` says: each best
    response starts at the candidate, a feasible point often on the boundary
    of many constraints.  On 5 random 16-unicycle games (altro joint solves)
    best responses with ``altro`` failed from the candidate, with FATROP 1/5
    games were certified, with IPOPT 4/5 (the independent check: 4/5).
    """
    s = settings if settings is not None else SolverSettings()
    return dataclasses.replace(s, backend="ipopt", tol=min(s.tol, 1e-8))


class EquilibriumCertifier:
    """Builds every agent's best-response OCP once; certifies many solutions.

    Parameters
    ----------
    game : Game
    settings : SolverSettings, optional
        Settings of the joint solve; the best responses use
        :func:`best_response_settings` of them.
    tol : float
        Relative gap tolerance.
    fresh_start : bool
        Also solve each best response from the default initial guess (not
        only from the candidate) and keep the better; catches improving
        deviations that are far from the candidate.

    Attributes
    ----------
    best_response : dict name -> TrajectoryOCP
        The agents whose best responses are checked (callers may drop some,
        e.g. agents whose per-solve input boxes the problems do not model).
    """

    def __init__(self, game: Game, settings: SolverSettings | None = None, tol: float = 1e-4,
                 fresh_start: bool = True):
        self.game = game
        self.tol = float(tol)
        self.fresh_start = fresh_start
        br_settings = best_response_settings(settings)
        self.feasibility_tol = br_settings.feasibility_tol
        self.best_response = {a.name: TrajectoryOCP(game, br_settings, free=[a.name])
                              for a in game.agents}

    def certify(self, solution: Solution, x0: Mapping[str, np.ndarray],
                goals: Mapping[str, np.ndarray], ocp: TrajectoryOCP | None = None) -> Certificate:
        """Certify ``solution`` (a joint solution from ``x0`` toward ``goals``)."""
        t0 = time.perf_counter()
        names = list(self.best_response)
        finite = all(np.all(np.isfinite(solution.states[n])) and
                     np.all(np.isfinite(solution.inputs[n])) for n in self.game.names)
        if not finite:
            # A non-finite candidate is no equilibrium; there is nothing to fix others to.
            none = {n: None for n in names}
            cert = Certificate(none, dict(none), float("inf"), {}, self.tol, False, {},
                               reason="the candidate has non-finite trajectories",
                               time_s=time.perf_counter() - t0)
            solution.certificate = cert
            return cert
        gaps, br_costs, brs, starts, notes, attempts, rel = {}, {}, {}, {}, {}, {}, {}
        violation = 0.0
        guess = straight_bowed_guess(self.game, x0, goals)
        for name in names:
            v, attempts[name], results = self._respond(name, solution, x0, goals, guess)
            violation = max(violation, v)
            ok = [a for a in attempts[name] if a.success]
            J = float(solution.costs[name])
            if not ok:
                gaps[name] = br_costs[name] = starts[name] = None
                notes[name] = "best response failed from every start: " + \
                    ", ".join(a.describe() for a in attempts[name])
                rel[name] = np.inf
                continue
            win = min(ok, key=lambda a: a.cost)
            brs[name], starts[name], br_costs[name] = results[win.start], win.start, win.cost
            gaps[name] = J - win.cost
            notes[name] = _note(J, win, attempts[name], self.tol * max(1.0, abs(J)))
            # A non-finite cost or gap can never certify (NaN is not <= tol).
            rel[name] = gaps[name] / max(1.0, abs(J)) if np.isfinite(gaps[name]) else np.inf
        kkt = {}
        if ocp is not None and solution.lam_g is not None and set(ocp.free) == set(self.game.names):
            p = ocp.params(x0, goals)
            kkt = ocp.kkt_residual(solution.w, p, solution.lam_g, solution.lam_x)
        nash_gap = float(max(rel.values())) if rel else float("inf")
        reason = _reason(solution, violation, self.feasibility_tol, gaps, rel, attempts,
                         self.tol)
        cert = Certificate(gaps, br_costs, nash_gap, kkt, self.tol, not reason, brs,
                           reason=reason, start_per_agent=starts, note_per_agent=notes,
                           attempts_per_agent=attempts, time_s=time.perf_counter() - t0)
        solution.certificate = cert
        return cert

    def _respond(self, name, solution, x0, goals, guess):
        """Agent ``name``'s best response from every start.

        Returns
        -------
        (float, list of Attempt, dict start -> Solution)
            The candidate's largest violation in this agent's problem, and
            the solves in :data:`STARTS` order.
        """
        br = self.best_response[name]
        others = [n for n in self.game.names if n != name]
        fixed_x = {n: solution.states[n] for n in others}
        fixed_u = {n: solution.inputs[n] for n in others}
        # The candidate must be feasible for this agent's problem (its dynamics,
        # bounds, every constraint involving it): checked here, not taken from
        # the joint solver's word.
        own = ({name: solution.states[name]}, {name: solution.inputs[name]})
        violation = br.violation(br.pack(*own), br.params(x0, goals, fixed_x, fixed_u))
        initials = {"candidate": own}
        if self.fresh_start:
            initials["fresh"] = ({name: guess[0][name]}, {name: guess[1][name]})
        tried, results = [], {}
        for start, initial in initials.items():
            r = br.solve(x0, goals, initial=initial, fixed_states=fixed_x, fixed_inputs=fixed_u)
            tried.append(Attempt(start, r.status, float(r.costs[name]), r.iterations,
                                 r.solve_time_s))
            results[start] = r
        return violation, tried, results


def _note(J: float, win: Attempt, tried: List[Attempt], slack: float) -> str:
    """Which start won and why each other start lost or failed.

    ``slack``: how far above the candidate's cost ``J`` the kept best
    response may end before the note calls it a worse local point.
    """
    words = [f"{win.start} start kept ({win.cost:.6g} vs candidate {J:.6g})"]
    for a in tried:
        if a is win:
            continue
        if a.success:
            words.append(f"{a.start} start ended higher ({a.cost:.6g})")
        else:
            words.append(f"{a.start} start failed: {a.status} after {a.iterations} it.")
    if win.cost > J + slack:
        words.append("every start ended above the candidate's cost (a worse local point): "
                     + ("no improvement found from the candidate" if _candidate_start_solved(tried)
                        else "inconclusive, the candidate's neighbourhood was not explored"))
    return "; ".join(words)


def _reason(solution, violation, feas_tol, gaps, rel, attempts, tol) -> str:
    """Why the certificate fails, in words (``""`` when it holds).

    ``gaps``, ``rel``, ``attempts``: per agent, the gap (``None``: every start
    failed), the relative gap (``inf`` when failed) and the solves.
    """
    if not solution.success:
        return f"the candidate's solve did not succeed (status {solution.status})"
    if not violation <= feas_tol:
        return f"the candidate violates its constraints by {violation:.2e} (> {feas_tol:g})"
    if not rel:
        return "no best response to check"
    improving = {n: r for n, r in rel.items() if np.isfinite(r) and r > tol}
    if improving:
        worst = max(improving, key=improving.get)
        return f"{worst} improves by {gaps[worst]:.3e} (relative {rel[worst]:.2e} > {tol:g})"
    failed = [n for n, r in rel.items() if not np.isfinite(r)]
    if failed:
        return f"best response of {', '.join(failed)} failed from every start"
    # The candidate start failed and the others ended above the candidate:
    # nothing explored the candidate's neighbourhood.  (A candidate start that
    # converged higher did explore it and found no improvement.)
    worse = [n for n, r in rel.items() if r < -tol and not _candidate_start_solved(attempts[n])]
    if worse:
        return (f"best response of {', '.join(worse)} inconclusive: the candidate start "
                f"failed and the others ended above the candidate's cost")
    return ""


def _candidate_start_solved(attempts: List[Attempt]) -> bool:
    return any(a.start == "candidate" and a.success for a in attempts)


def solve_certified(ocp: PotentialOCP, certifier: EquilibriumCertifier,
                    x0: Mapping[str, np.ndarray], goals: Mapping[str, np.ndarray],
                    max_rounds: int = 3, initial=None, log=None) -> Solution:
    """Solve, certify, and if some agent can improve, descend and re-solve.

    An improving best response replaces that agent's trajectory (the result is
    feasible: the best response kept every constraint that involves the agent,
    and the others did not move), which lowers the potential by the gap; the
    joint solve restarted there ends at a better equilibrium.  Stops when the
    certificate holds or after ``max_rounds`` rounds (the last solution and its
    certificate are returned either way; ``solution.certificate.certified``
    tells which).
    """
    sol = ocp.solve(x0, goals, initial=initial)
    cert = certifier.certify(sol, x0, goals, ocp)
    rounds = 1
    while sol.success and not cert.certified and rounds < max_rounds:
        worst = max((n for n, g in cert.nash_gap_per_agent.items() if g is not None),
                    key=lambda n: cert.nash_gap_per_agent[n], default=None)
        if worst is None or worst not in cert.best_responses:
            break
        states, inputs = dict(sol.states), dict(sol.inputs)
        states[worst] = cert.best_responses[worst].states[worst]
        inputs[worst] = cert.best_responses[worst].inputs[worst]
        if log:
            log(f"certificate: agent {worst} improves by {cert.nash_gap_per_agent[worst]:.3e}; "
                f"re-solving from its best response")
        sol = ocp.solve(x0, goals, initial=(states, inputs))
        cert = certifier.certify(sol, x0, goals, ocp)
        rounds += 1
    sol.certificate_rounds = rounds
    return sol
