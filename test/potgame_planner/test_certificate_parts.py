"""The certificate's verdict logic on hand-made attempts (no solve): reasons, notes, reports."""
from types import SimpleNamespace

import numpy as np
import pytest

from potgame_planner.certificate import (Attempt, Certificate, _candidate_start_solved,
                                         _note, _reason, best_response_settings)
from potgame_planner.settings import SolverSettings

TOL = 1e-4


def _ok(start, cost, it=7):
    return Attempt(start, "solved", cost, it, 0.01)


def _bad(start, status="timeout", it=12):
    return Attempt(start, status, float("nan"), it, 0.02)


def test_an_attempt_succeeds_only_solved_with_a_finite_cost():
    assert _ok("candidate", 1.0).success
    assert not Attempt("candidate", "solved", float("inf"), 3, 0.0).success
    assert not Attempt("fresh", "failed", 1.0, 3, 0.0).success
    assert _ok("fresh", 12.3456789).describe() == "fresh start 12.3457"
    assert _bad("candidate").describe() == "candidate start timeout after 12 it."


def test_candidate_start_solved_looks_at_the_candidate_start_only():
    assert _candidate_start_solved([_bad("fresh"), _ok("candidate", 1.0)])
    assert not _candidate_start_solved([_ok("fresh", 1.0), _bad("candidate")])
    assert not _candidate_start_solved([])


def test_best_response_settings_are_ipopt_at_a_tight_tolerance_with_the_callers_caps():
    s = SolverSettings(backend="altro", tol=1e-4, max_iter=77, feasibility_tol=3e-6,
                       max_wall_time_s=0.5)
    br = best_response_settings(s)
    assert (br.backend, br.tol, br.max_iter, br.feasibility_tol, br.max_wall_time_s) == (
        "ipopt", 1e-8, 77, 3e-6, 0.5)
    assert best_response_settings(SolverSettings(tol=1e-10)).tol == 1e-10
    assert s.backend == "altro" and s.tol == 1e-4                  # the caller's untouched
    default = best_response_settings()
    assert default.backend == "ipopt" and default.max_iter == SolverSettings().max_iter


def _sol(success=True, status="solved"):
    return SimpleNamespace(success=success, status=status)


def test_reason_in_order_of_precedence():
    a = {"a": [_ok("candidate", 1.0)], "b": [_ok("candidate", 2.0)]}
    fine = dict(gaps={"a": 0.0, "b": 0.0}, rel={"a": 0.0, "b": 0.0}, attempts=a, tol=TOL)
    assert _reason(_sol(), 1e-6, 1e-5, **fine) == ""
    assert _reason(_sol(), 1e-5, 1e-5, **fine) == ""                  # at the tolerance
    assert _reason(_sol(False, "max_iter"), 0.0, 1e-5, **fine) == (
        "the candidate's solve did not succeed (status max_iter)")
    assert _reason(_sol(), 2e-5, 1e-5, **fine) == (
        "the candidate violates its constraints by 2.00e-05 (> 1e-05)")
    assert _reason(_sol(), float("nan"), 1e-5, **fine).startswith("the candidate violates")
    assert _reason(_sol(), 0.0, 1e-5, {}, {}, {}, TOL) == "no best response to check"


def test_reason_names_the_worst_improver_then_failures_then_inconclusive():
    att = {"a": [_ok("candidate", 1.0)], "b": [_ok("candidate", 1.0)],
           "c": [_ok("candidate", 1.0)]}
    gaps = {"a": 0.3, "b": 0.5, "c": TOL}
    rel = {"a": 0.3, "b": 0.5, "c": TOL}                      # c exactly at tol: fine
    assert _reason(_sol(), 0.0, 1e-5, gaps, rel, att, TOL) == (
        "b improves by 5.000e-01 (relative 5.00e-01 > 0.0001)")
    swapped = {"a": 0.5, "b": 0.3}                            # the largest, not the last name
    assert _reason(_sol(), 0.0, 1e-5, swapped, swapped, att, TOL).startswith("a improves")
    assert _reason(_sol(), 0.0, 1e-5, {"c": TOL}, {"c": TOL}, att, TOL) == ""
    # a failed agent is named, but an improver takes precedence
    rel_f = {"a": np.inf, "b": 0.0, "c": np.inf}
    gaps_f = {"a": None, "b": 0.0, "c": None}
    assert _reason(_sol(), 0.0, 1e-5, gaps_f, rel_f, att, TOL) == (
        "best response of a, c failed from every start")
    assert _reason(_sol(), 0.0, 1e-5, {**gaps_f, "b": 0.2}, {**rel_f, "b": 0.2}, att,
                   TOL).startswith("b improves")
    # below -tol: inconclusive only where the candidate start failed
    worse = {"a": [_bad("candidate"), _ok("fresh", 2.0)], "b": [_ok("candidate", 2.0)],
             "c": [_bad("candidate"), _ok("fresh", 1.0)]}
    rel_w = {"a": -0.5, "b": -0.5, "c": -TOL}
    assert _reason(_sol(), 0.0, 1e-5, rel_w, rel_w, worse, TOL) == (
        "best response of a inconclusive: the candidate start failed and the others "
        "ended above the candidate's cost")
    both = {**rel_w, "c": -0.5}
    assert _reason(_sol(), 0.0, 1e-5, both, both, worse, TOL).startswith(
        "best response of a, c inconclusive")
    assert _reason(_sol(), 0.0, 1e-5, {"b": -0.5}, {"b": -0.5}, worse, TOL) == ""


def test_note_says_which_start_won_and_why_the_other_lost():
    win, other = _ok("candidate", 0.9), _ok("fresh", 1.25)
    assert _note(1.0, win, [win, other], 1e-4) == (
        "candidate start kept (0.9 vs candidate 1); fresh start ended higher (1.25)")
    win, failed = _ok("fresh", 0.5), _bad("candidate", "infeasible", 40)
    assert _note(1.0, win, [failed, win], 1e-4) == (
        "fresh start kept (0.5 vs candidate 1); candidate start failed: infeasible after 40 it.")
    higher = _ok("candidate", 1.2)
    assert _note(1.0, higher, [higher], 0.1).endswith(
        "every start ended above the candidate's cost (a worse local point): "
        "no improvement found from the candidate")
    fresh_higher = _ok("fresh", 1.2)
    assert _note(1.0, fresh_higher, [_bad("candidate"), fresh_higher], 0.1).endswith(
        "inconclusive, the candidate's neighbourhood was not explored")
    assert "above" not in _note(1.0, _ok("candidate", 1.1), [_ok("candidate", 1.1)], 0.1)


def _cert(**kw):
    base = dict(nash_gap_per_agent={"a": 1e-5, "b": None},
                best_response_cost_per_agent={"a": 2.0, "b": None}, nash_gap=np.inf,
                kkt_residual_per_agent={"a": 1e-7}, tol=TOL, certified=False,
                best_responses={}, reason="best response of b failed from every start",
                start_per_agent={"a": "candidate", "b": None},
                note_per_agent={"a": "candidate start kept", "b": "all failed"},
                attempts_per_agent={"a": [_ok("candidate", 2.0), _ok("fresh", 3.0)],
                                    "b": [_bad("candidate"), _bad("fresh")]},
                time_s=0.5)
    base.update(kw)
    return Certificate(**base)


def test_to_dict_has_every_published_key_and_no_infinity():
    d = _cert().to_dict()
    assert d == {"nash_gap_per_agent": {"a": 1e-5, "b": None},
                 "best_response_cost_per_agent": {"a": 2.0, "b": None}, "nash_gap": None,
                 "kkt_residual_per_agent": {"a": 1e-7}, "certified": False,
                 "certificate_tol": TOL,
                 "certificate_reason": "best response of b failed from every start",
                 "best_response_start_per_agent": {"a": "candidate", "b": None},
                 "best_response_note_per_agent": {"a": "candidate start kept",
                                                  "b": "all failed"},
                 "certification_time_s": 0.5}
    assert _cert(nash_gap=2e-6).to_dict()["nash_gap"] == 2e-6


def test_summary_gives_the_verdict_every_agent_and_notes_where_something_went_wrong():
    text = _cert().summary()
    lines = text.split("\n")
    assert lines[0] == ("NOT certified (best response of b failed from every start): "
                        "nash_gap inf (tol 0.0001), 0.50 s; a gap +1.00e-05 kkt 1.0e-07 "
                        "(candidate); b gap failed kkt nan")
    assert lines[1:] == ["  b: all failed"]              # a: both starts solved, no note
    ok = _cert(nash_gap_per_agent={"a": 1e-5}, nash_gap=5e-6, certified=True, reason="",
               attempts_per_agent={"a": [_ok("candidate", 2.0), _bad("fresh")]})
    lines = ok.summary().split("\n")
    assert lines[0].startswith("certified GNE: nash_gap 5.00e-06 (tol 0.0001), 0.50 s; a gap")
    assert lines[1:] == ["  a: candidate start kept"]     # the failed fresh start is noted
    # a kept best response clearly above the candidate's cost is noted too
    worse = _cert(nash_gap_per_agent={"a": -0.5}, best_response_cost_per_agent={"a": 2.5},
                  attempts_per_agent={"a": [_ok("candidate", 2.5)]})
    assert worse.summary().split("\n")[1:] == ["  a: candidate start kept"]
    slight = _cert(nash_gap_per_agent={"a": -1e-5}, best_response_cost_per_agent={"a": 2.0},
                   attempts_per_agent={"a": [_ok("candidate", 2.0)]})
    assert slight.summary().split("\n")[1:] == []


# ------------------------------------------------------------ solve_certified
class _FakeOCP:
    """Records every solve; returns a solution with ``success`` as scripted (default True)."""

    def __init__(self, success=()):
        self.success = list(success)
        self.initials = []

    def solve(self, x0, goals, initial=None):
        self.initials.append(initial)
        k = len(self.initials)
        return SimpleNamespace(success=self.success.pop(0) if self.success else True,
                               states={"a": np.full(2, k), "b": np.full(2, -k)},
                               inputs={"a": np.full(1, k), "b": np.full(1, -k)})


class _FakeCertifier:
    """Scripted certificates; records the ``ocp`` each certify was given."""

    def __init__(self, certs):
        self.certs = list(certs)
        self.ocps = []

    def certify(self, sol, x0, goals, ocp=None):
        self.ocps.append(ocp)
        assert len(self.ocps) <= 10, "solve_certified does not stop"
        return self.certs.pop(0) if len(self.certs) > 1 else self.certs[0]


def _improvable(gaps, with_br=True):
    br = {n: SimpleNamespace(states={n: np.full(2, 9.0)}, inputs={n: np.full(1, 9.0)})
          for n, g in gaps.items() if g is not None and with_br}
    return SimpleNamespace(certified=False, nash_gap_per_agent=gaps, best_responses=br)


CERTIFIED = SimpleNamespace(certified=True, nash_gap_per_agent={"a": 0.0, "b": 0.0},
                            best_responses={})


def test_solve_certified_restarts_from_the_worst_agents_best_response():
    from potgame_planner.certificate import solve_certified
    ocp, logs = _FakeOCP(), []
    cert = _FakeCertifier([_improvable({"a": 0.1, "b": 0.4}), CERTIFIED])
    start = ({"a": 0}, {"a": 0})
    sol = solve_certified(ocp, cert, {}, {}, initial=start, log=logs.append)
    assert ocp.initials[0] is start and len(ocp.initials) == 2
    states, inputs = ocp.initials[1]
    assert states["b"][0] == 9.0 and inputs["b"][0] == 9.0           # b improved most
    assert states["a"][0] == 1 and inputs["a"][0] == 1                # a as solved
    assert cert.ocps == [ocp, ocp] and sol.certificate_rounds == 2
    assert logs == ["certificate: agent b improves by 4.000e-01; re-solving from its best "
                    "response"]


@pytest.mark.parametrize("max_rounds", [1, 2, 3])
def test_solve_certified_stops_after_max_rounds(max_rounds):
    from potgame_planner.certificate import solve_certified
    ocp = _FakeOCP()
    sol = solve_certified(ocp, _FakeCertifier([_improvable({"a": 0.2, "b": None})]), {}, {},
                          max_rounds=max_rounds)
    assert len(ocp.initials) == max_rounds and sol.certificate_rounds == max_rounds


def test_solve_certified_default_is_three_rounds_and_none_after_a_certificate():
    from potgame_planner.certificate import solve_certified
    ocp = _FakeOCP()
    solve_certified(ocp, _FakeCertifier([_improvable({"a": 0.2, "b": 0.1})]), {}, {})
    assert len(ocp.initials) == 3
    ocp = _FakeOCP()
    sol = solve_certified(ocp, _FakeCertifier([CERTIFIED]), {}, {})
    assert len(ocp.initials) == 1 and sol.certificate_rounds == 1


@pytest.mark.parametrize("success, certs, solves", [
    ([False], [_improvable({"a": 0.2, "b": 0.1})], 1),     # a failed solve is not descended
    ([], [_improvable({"a": None, "b": None})], 1),         # nobody has a best response
    ([], [_improvable({"a": 0.3, "b": None}, with_br=False)], 1),   # gap but no trajectory
])
def test_solve_certified_stops_when_there_is_nothing_to_descend_to(success, certs, solves):
    from potgame_planner.certificate import solve_certified
    ocp = _FakeOCP(success)
    sol = solve_certified(ocp, _FakeCertifier(certs), {}, {})
    assert len(ocp.initials) == solves and sol.certificate_rounds == 1
    assert sol.states["a"][0] == 1                          # the solution itself is returned


def test_summary_notes_an_agent_without_records_and_the_worse_threshold_is_relative():
    lost = _cert(nash_gap_per_agent={"c": None}, attempts_per_agent={}, note_per_agent={})
    assert lost.summary().split("\n")[1:] == ["  c: "]

    def noted(gap, br_cost):
        c = _cert(nash_gap_per_agent={"a": gap}, best_response_cost_per_agent={"a": br_cost},
                  attempts_per_agent={"a": [_ok("candidate", br_cost)]}, tol=0.125)
        return len(c.summary().split("\n")) > 1
    # worse = gap < -tol * max(1, |J|) with J = gap + best-response cost (exact binary values)
    assert not noted(-0.25, 2.25)          # exactly at -0.125 * 2: not worse
    assert noted(-0.2501, 2.2501)
    assert not noted(-0.1, 2.1)            # within the relative slack
    assert noted(-0.15, 1.15)              # |J| = 1: slack 0.125
    assert not noted(-0.1, 0.3)            # |J| < 1: slack is tol itself
