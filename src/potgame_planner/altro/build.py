"""Build one structure's compiled ALTRO library in a child process.

Why a process: building the horizon functions
(:func:`~potgame_planner.altro.ilqr.build_functions`, symbolic work in
Python) and generating their C code hold the GIL for seconds (the rod scene)
to minutes (16 drones), and the compiler needs a core; a planner that keeps
solving meanwhile (``SolverSettings.altro_codegen = "background"``) would
stall behind a thread doing that.  A child process has its own interpreter,
runs on the other core and is niced by :data:`BUILD_NICE` so the solves keep
priority; the parent only polls it (:meth:`BuildJob.poll`).

Protocol: the parent writes ``job.json`` (the serialised stage functions,
the horizon, the cache directory, the compiler, the ``(flags, key)``
candidates in order, the Riccati variant and the C files compiled with the
generated code) into a fresh directory under the cache and runs
``python -m potgame_planner.altro.build job.json`` with its output going to
files there.  The child builds the horizon functions from the deserialised
stage functions, tries the candidates in order
(:func:`~potgame_planner.altro.codegen._build`: generate, compile, move the
library into the cache atomically) and prints one JSON line ``{"ok", "key",
"flags", "compile_time_s", "reason"}``; exit code 0 iff the library is
there.  A library is only ever moved into the cache complete, so a parent
that dies leaves no broken file, and builders take turns (one per cache
directory at a time, see :func:`run`).  A build outlives a parent that
exits or is killed on its own (it finishes into the cache for the next
start); a signal to the whole process group (Ctrl-C in a terminal, a
launch file's shutdown) ends it with the rest.
"""
from __future__ import annotations

import fcntl
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Dict, Optional

import casadi as ca

from . import riccati as loops

#: Niceness added to the build process (the planner's solves come first).
BUILD_NICE = 5


class StageProblem:
    """What :func:`~.ilqr.build_functions` reads of an AltroProblem, from its stage functions.

    Parameters
    ----------
    stage : dict name -> Function
        ``f (x, u) -> x+``, ``stage_cost (x, u, p)``, ``term_cost (x, p)``,
        ``stage_con (x, u, p) -> (nc,)``, ``term_con (x, p) -> (n_st,)``.
    horizon : int
    """

    def __init__(self, stage: Dict[str, ca.Function], horizon: int):
        for name, f in stage.items():
            setattr(self, name, f)
        self.T = int(horizon)
        self.nx, self.nu = self.f.size1_in(0), self.f.size1_in(1)
        self.np_stage = self.stage_cost.size1_in(2)
        self.nc, self.n_st = self.stage_con.size1_out(0), self.term_con.size1_out(0)


class BuildJob:
    """One structure's library being built by a child process.

    Parameters
    ----------
    stage : dict name -> Function
        :func:`~.codegen.stage_functions` of the problem.
    horizon : int
    root : Path
        Cache directory.
    cc : str
        C compiler.
    candidates : list of (flags, key)
        Tried in order; the first that compiles is kept.
    riccati : {"unrolled", "loops"}
        The backward pass's variant (:mod:`~.riccati`).
    """

    def __init__(self, stage, horizon: int, root: Path, cc: str, candidates,
                 riccati: str = "unrolled"):
        root = Path(root)
        root.mkdir(parents=True, exist_ok=True)
        self.root = root
        self.started = time.perf_counter()
        self._dir = Path(tempfile.mkdtemp(prefix="build_", dir=root))
        job = {"stage": {n: f.serialize() for n, f in stage.items()}, "horizon": int(horizon),
               "root": str(root), "cc": cc, "riccati": riccati,
               # the C file the key hashed (read when the job is made)
               "sources": [str(loops.SOURCE)] if riccati == "loops" else [],
               "candidates": [[list(flags), key] for flags, key in candidates]}
        (self._dir / "job.json").write_text(json.dumps(job))
        # the child imports this package from where the parent found it
        pkg_root = str(Path(__file__).resolve().parents[2])
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(p for p in (pkg_root, env.get("PYTHONPATH"))
                                            if p)
        with open(self._dir / "out.json", "w") as out, open(self._dir / "err.txt", "w") as err:
            self._proc = subprocess.Popen(
                [sys.executable, "-m", "potgame_planner.altro.build",
                 str(self._dir / "job.json")], stdout=out, stderr=err,
                stdin=subprocess.DEVNULL, env=env)
        self._result: Optional[dict] = None

    def poll(self) -> Optional[dict]:
        """The result once the child has exited, else None (never blocks).

        Returns
        -------
        dict or None
            ``{"ok": bool, "path": str or None, "flags": str,
            "compile_time_s": float (the child's build), "elapsed_s": float
            (since the job started), "reason": str}``.
        """
        if self._result is None and self._proc.poll() is not None:
            self._result = self._collect()
        return self._result

    def wait(self, timeout_s: float | None = None) -> dict:
        """Block until the child is done (``subprocess.TimeoutExpired`` after ``timeout_s``)."""
        self._proc.wait(timeout_s)
        return self.poll()

    def _collect(self) -> dict:
        code = self._proc.returncode
        try:
            line = (self._dir / "out.json").read_text().strip().splitlines()[-1]
            out = json.loads(line)
        except (OSError, IndexError, ValueError):
            err = (self._dir / "err.txt").read_text(errors="replace").strip()
            out = {"ok": False, "reason": f"build process exited with code {code}: "
                                          f"{err[-300:] or 'no output'}"}
        shutil.rmtree(self._dir, ignore_errors=True)
        ok = bool(out.get("ok")) and code == 0
        path = str(self.root / f"altro_{out['key']}.so") if ok else None
        return {"ok": ok, "path": path, "flags": out.get("flags", ""),
                "compile_time_s": float(out.get("compile_time_s", 0.0)),
                "elapsed_s": time.perf_counter() - self.started,
                "reason": out.get("reason", "")}


def run(job: dict) -> dict:
    """Build the library of ``job`` (the child's work; see the module docstring).

    Builders take turns, one at a time per cache directory (a lock file):
    the compiler gets one core and the planner keeps the other, and a second
    builder of the same structure -- e.g. from a solver process restarted
    while the first still compiles, or a decomposition's components of one
    shape -- waits and then finds the library built.
    """
    root = Path(job["root"])
    with open(root / "altro_build.lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)        # released when the file closes
        for flags, key in job["candidates"]:
            if (root / f"altro_{key}.so").exists():
                return {"ok": True, "key": key, "flags": " ".join(flags),
                        "compile_time_s": 0.0, "reason": ""}
        return _run(job, root)


def _run(job: dict, root: Path) -> dict:
    from .codegen import _build
    from .ilqr import build_functions, function_names
    t0 = time.perf_counter()
    riccati = job["riccati"]
    stage = {n: ca.Function.deserialize(s) for n, s in job["stage"].items()}
    funcs = build_functions(StageProblem(stage, job["horizon"]), riccati)
    names = {role: f.name() for role, f in funcs.items()}
    if names != function_names(riccati):
        return {"ok": False, "reason": f"horizon functions {names} are not the names "
                                       f"the loader expects ({function_names(riccati)})"}
    sources = tuple(job["sources"]) if riccati == "loops" else ()
    errors = []
    for flags, key in job["candidates"]:
        try:
            _build(funcs, key, root, job["cc"], root / f"altro_{key}.so", tuple(flags),
                   sources)
        except (OSError, RuntimeError) as e:
            errors.append(f"{' '.join(flags)}: {str(e).strip()[:300]}")
            continue
        return {"ok": True, "key": key, "flags": " ".join(flags),
                "compile_time_s": time.perf_counter() - t0, "reason": ""}
    return {"ok": False, "reason": "; ".join(errors),
            "compile_time_s": time.perf_counter() - t0}


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        os.nice(BUILD_NICE)
    except OSError:
        pass                              # not allowed here: build at the same priority
    job = json.loads(Path(argv[0]).read_text())
    out = run(job)
    print(json.dumps(out), flush=True)
    return 0 if out["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
