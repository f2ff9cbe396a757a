"""The outcome of one planning cycle (:class:`PlanResult`) and the planner's modes."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional

from ..setpoints import Plan

MODES = ("idle", "plan", "tail", "hover", "evade")


@dataclass
class PlanResult:
    """Outcome of one planning cycle.

    Attributes
    ----------
    stamp : float
        The cycle's time ``now`` (s).
    mode : str
        One of :data:`MODES` right after the cycle.
    reason : str
        Why the cycle fell back (empty in ``plan`` mode).
    status : str
        The solver's status (``solved``, ``infeasible``, ``timeout``, ...),
        or ``skipped`` when no solve was attempted (bad inputs).
    solved : bool
        A new plan was adopted.
    solve_time_s : float or None
        Wall time of the solver call (s).
    cycle_time_s : float
        Wall time of the whole cycle (s).
    iterations : int or None
    deadline_miss : bool
        ``cycle_time_s > period_s``.
    stale : list of str
        Bodies whose pose was missing or older than ``pose_timeout_s``.
    invalid : dict name -> str
        Bodies whose latest pose was rejected, and why.
    plan : Plan or None
        The active plan after the cycle (possibly an older one in ``tail``).
    certificate : dict or None
        The newest plan's certificate known at the end of the cycle (the
        status's ``certificate``; an adopted plan's own comes back in a later
        cycle), ``None`` before the first.
    """

    stamp: float
    mode: str
    reason: str
    status: str
    solved: bool
    solve_time_s: Optional[float]
    cycle_time_s: float
    iterations: Optional[int]
    deadline_miss: bool
    stale: List[str] = field(default_factory=list)
    invalid: Dict[str, str] = field(default_factory=dict)
    plan: Optional[Plan] = None
    certificate: Optional[dict] = None
