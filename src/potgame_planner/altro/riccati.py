"""The ``loops`` backward pass: CasADi's stage expansions, then ``riccati.c``'s recursion.

At larger sizes the unrolled backward pass (:func:`~.ilqr._riccati_step`:
every product, the Cholesky factor and the triangular solves of ``Q_uu``
unrolled into scalar code) is straight-line code too long for any cache: 16
unicycles, 48 states x 32 inputs, ~175k instructions per stage, run at about
0.6 instructions per cycle.  The ``loops`` variant splits the pass in two:
the generated ``altro_expand`` evaluates every stage's gradient, Hessian
blocks and dynamics Jacobians (independent across stages, still generated
code, a fraction of the size), and :func:`potgame_riccati` in ``riccati.c``
runs the recursion over them in loops over contiguous columns, which the
compiler vectorises, with ``A`` and ``B`` as sparse columns.  Both are
compiled into one library (:mod:`~.codegen`); the results are the same
quantities as the unrolled pass, to rounding.

Which one runs is ``SolverSettings.altro_riccati`` (:func:`choose`).
"""
from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

#: The C source compiled into every ``loops`` library.
SOURCE = Path(__file__).with_name("riccati.c")

#: ``auto`` picks ``loops`` from this many inputs per stage on (see :func:`choose`).
#: Measured on the circle swap (unicycles, T = 50; docs/benchmarks.md): unrolled
#: is faster at 2 unicycles (4 inputs), the two tie at 4-6 (8-12 inputs), loops
#: wins from 8 (16 inputs: 0.45 against 0.53 ms per iteration; 16 unicycles 2.2
#: against 5.6 ms); checked on other problems: the rod pair with two people (16
#: inputs, T = 5: mean 0.57 against 0.62 ms per solve) and swarm_eight's
#: 8-drone component (48 inputs: p50 2.6 against 7.1 ms).
LOOPS_FROM_NU = 16


def choose(setting: str, nu: int, compiled: bool) -> str:
    """The Riccati variant to build: ``"unrolled"`` or ``"loops"``.

    Parameters
    ----------
    setting : {"auto", "unrolled", "loops"}
        ``SolverSettings.altro_riccati``.
    nu : int
        Inputs per stage of the problem (all free agents together).
    compiled : bool
        Whether the functions will be compiled: without a compiler (or with
        ``altro_codegen: off``) the functions run in CasADi's virtual machine,
        where only the unrolled variant exists.
    """
    if not compiled:
        return "unrolled"
    if setting == "auto":
        return "loops" if nu >= LOOPS_FROM_NU else "unrolled"
    return setting


class _Dims(ctypes.Structure):
    _fields_ = [("T", ctypes.c_int), ("nx", ctypes.c_int), ("nu", ctypes.c_int),
                ("a_colind", ctypes.POINTER(ctypes.c_int)),
                ("a_row", ctypes.POINTER(ctypes.c_int)),
                ("b_colind", ctypes.POINTER(ctypes.c_int)),
                ("b_row", ctypes.POINTER(ctypes.c_int))]


class LoopBackward:
    """The backward pass of a ``loops`` library, bound to a workspace.

    Calling it (or its ``ev``) evaluates ``altro_expand`` into the workspace's
    expansion arrays, then ``potgame_riccati`` from them into ``ws.L``,
    ``ws.Y``, ``ws.y``, ``ws.dV``, ``ws.pmin`` -- what the unrolled
    ``altro_backward`` writes.

    Parameters
    ----------
    expand : Bound
        ``altro_expand`` bound to the workspace.
    library : str or Path
        The compiled library holding ``potgame_riccati``.
    ws : Workspace
        With the expansion arrays and ``A``'s and ``B``'s patterns
        (``Workspace(prob, riccati="loops")``).
    """

    def __init__(self, expand, library, ws):
        lib = ctypes.CDLL(str(library))
        if not hasattr(lib, "potgame_riccati"):
            raise RuntimeError(f"ALTRO: {library} has no potgame_riccati (not a loops "
                               "library); delete it to have it rebuilt")
        self._fn = lib.potgame_riccati
        self._fn.restype = ctypes.c_int
        lib.potgame_riccati_work.restype = ctypes.c_long
        lib.potgame_riccati_work.argtypes = [ctypes.c_int, ctypes.c_int]
        self._lib = lib
        self.expand = expand
        nx, nu = ws.X.shape[0], ws.U.shape[0]
        pa, pb = ws.patterns
        self._ints = [np.ascontiguousarray(a, dtype=np.intc) for a in
                      (pa.colind(), pa.row(), pb.colind(), pb.row())]
        if ws.Anz.shape[0] != pa.nnz() or ws.Bnz.shape[0] != pb.nnz():
            raise RuntimeError("ALTRO loops backward: the library's A/B nonzeros "
                               f"({ws.Anz.shape[0]}, {ws.Bnz.shape[0]}) do not match the "
                               f"dynamics' patterns ({pa.nnz()}, {pb.nnz()})")
        ptr = lambda a: a.ctypes.data_as(ctypes.POINTER(ctypes.c_int))
        self._dims = _Dims(ws.U.shape[1], nx, nu, *[ptr(a) for a in self._ints])
        self._work = np.zeros(int(lib.potgame_riccati_work(nx, nu)))
        self._ws = ws
        d = lambda a: ctypes.c_void_p(a.ctypes.data)
        self._args = [ctypes.byref(self._dims)] + [d(a) for a in (
            ws.Anz, ws.Bnz, ws.gx, ws.gu, ws.Hxx, ws.Huu, ws.Hxu, ws.gT, ws.HT)]
        self._outs = [d(a) for a in (ws.L, ws.Y, ws.y, ws.dV, ws.pmin, self._work)]
        self.ev = self._run

    def _run(self) -> None:
        self.expand()
        self._fn(*self._args, ctypes.c_double(float(self._ws.rho[0])), *self._outs)

    def __call__(self) -> None:
        self.ev()
