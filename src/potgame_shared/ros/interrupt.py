"""Ctrl-C ends a node once: a second SIGINT during shutdown is ignored.

``ros2 launch`` (stdin not a TTY) signals the whole process group, so a node
often gets SIGINT twice in quick succession.  With Python's default handler
the second one raises ``KeyboardInterrupt`` inside ``destroy_node()`` (a
traceback, exit -2, the run summary possibly lost).  :class:`InterruptOnce`
raises ``KeyboardInterrupt`` for the first SIGINT while the node runs and
ignores every SIGINT once :meth:`InterruptOnce.disarm` was called (shutdown
has begun) -- with ``SIG_IGN``, which Python keeps through interpreter
finalisation (a Python handler is reset to the default there, and a late
SIGINT would kill the exiting process: exit -2).  Initialise rclpy with ``signal_handler_options=
SignalHandlerOptions.SIGTERM`` so that rclpy leaves SIGINT to this handler.
"""
from __future__ import annotations

import signal


class InterruptOnce:
    """SIGINT handler: ``KeyboardInterrupt`` once while armed, ignored afterwards.

    Attributes
    ----------
    interrupted : bool
        A SIGINT arrived (armed or not).
    """

    def __init__(self) -> None:
        self.interrupted = False
        self._armed = True
        self._deferred = False

    def install(self) -> "InterruptOnce":
        """Make this the process's SIGINT handler (main thread only); returns ``self``."""
        signal.signal(signal.SIGINT, self._handle)
        return self

    def defer(self) -> None:
        """From now on a SIGINT only sets :attr:`interrupted` (no exception).

        For a spin loop that polls the flag between bounded waits: an
        exception raised asynchronously inside rclpy (e.g. while it builds a
        Task) leaves half-made objects whose finaliser prints a traceback.
        """
        self._deferred = True

    def disarm(self) -> None:
        """From now on SIGINT is ignored: call when leaving the spin, before any clean-up.

        The process keeps ignoring SIGINT (it is shutting down); a caller that
        goes on living restores its own handler.
        """
        self._armed = False
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    def _handle(self, signum, frame) -> None:
        self.interrupted = True
        if self._armed and not self._deferred:
            self._armed = False          # the second SIGINT must not interrupt the clean-up
            raise KeyboardInterrupt
