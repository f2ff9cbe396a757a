"""The guardian: hands every drone to its high-level commander when the planner goes silent.

A Crazyflie whose setpoint stream stops levels its attitude after 0.5 s and
cuts its motors after 2 s (the firmware's commander watchdog).  A planner
that exits cleanly calls ``notify_setpoints_stop`` itself; one that is killed
(``kill -9``), crashes or hangs cannot.  ``guardian_node`` watches each
drone's setpoint stream and the planner's heartbeat and, when either has been
silent longer than its timeout, calls ``notify_setpoints_stop`` (the
high-level commander then holds position) and, with ``action: land``, lands
the drone -- well inside the 2 s window.  It never plans and keeps no model:
:class:`~potgame_guardian.watch.SilenceWatch` is the whole decision.
"""
from .watch import GuardianConfig, SilenceWatch

__all__ = ["GuardianConfig", "SilenceWatch"]
