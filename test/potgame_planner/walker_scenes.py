"""Helpers shared by the receding planner's safety tests: one walker, a failing solver."""
import dataclasses
import math

from potgame_planner.receding import SolveOutcome


def one_walker(spec, start, heading):
    """The rod scenario with one person (h1) at ``start`` walking along ``heading``."""
    agents = []
    for a in spec.agents:
        if a.name == "h2":
            continue
        if a.name == "h1":
            far = [start[0] + 10 * math.cos(heading), start[1] + 10 * math.sin(heading)]
            a = dataclasses.replace(a, x0=[start[0], start[1], 1.0, heading],
                                    goal=[far[0], far[1], 1.0, heading])
        agents.append(a)
    cons = []
    for c in spec.constraints:
        if c.type == "min_distance":        # among the people: only one is left
            continue
        if c.around:
            c = dataclasses.replace(c, around=["h1"])
        cons.append(c)
    return dataclasses.replace(spec, agents=agents, constraints=cons)


class FailingSolver:
    """A solver whose every solve fails (the infeasible cycles of issue 9)."""

    build_time_s = 0.0

    def solve(self, req):
        return SolveOutcome("infeasible", "scripted", 5, 0.001, 1.0, None, None)

    def close(self):
        pass
