"""Compile the per-problem CasADi functions to C once, cache the shared library.

The ALTRO functions of one problem *structure* (agents, dynamics, costs,
constraints, horizon -- not the run-time data) are generated as one C file,
compiled with the system C compiler and loaded with :func:`casadi.external`.
The library is cached on disk under a key that hashes the *stage* functions
of :class:`~potgame_planner.altro.problem.AltroProblem` (dynamics, costs,
constraint rows: everything the structure puts into the code), the horizon,
the source of :mod:`~potgame_planner.altro.ilqr` (which turns the stage
functions into the horizon functions), the backward pass's variant (with
``loops``, the source of ``riccati.c``, compiled into the same library; see
:mod:`~potgame_planner.altro.riccati`), the CasADi version and the compiler
flags.  The stage functions are cheap to build; the horizon functions are not
(16 drones: minutes of symbolic work), so a cached structure is loaded
without building them, by name (:func:`~.ilqr.function_names`).

Building happens in a child process (:mod:`~potgame_planner.altro.build`):
``mode="auto"`` waits for it, ``mode="background"`` returns at once with the
running :class:`~potgame_planner.altro.build.BuildJob` (the caller plans
with something else meanwhile and loads the library when the job is done).

Flags: ``-O3 -march=native`` first -- code for this CPU's vector units;
measured at 16 unicycles (T = 50, 48 states x 32 inputs per stage) the
backward pass ran 5.7 ms per iteration against 8.6 ms with ``-O2`` (``-O3``
alone: 8.0, ``-O2 -march=native``: 6.7) -- and, if the compiler rejects
them, the portable ``-O2``.  A native library only runs on the CPU it was
built for, so its key also hashes the host CPU (model and feature flags):
a cache directory shared between machines then holds one library per CPU
instead of crashing on an illegal instruction.

Cache directory: ``$POTGAME_CACHE_DIR`` if set, else
``$XDG_CACHE_HOME/potgame``, else ``~/.cache/potgame``; a per-solver
``cache_dir`` overrides all of them (``SolverSettings.altro_cache_dir``).

Without a compiler (``shutil.which("gcc")`` and ``cc`` both absent), or with
``mode="off"``, the functions run in CasADi's virtual machine; ``auto`` logs
that once.
"""
from __future__ import annotations

import hashlib
import logging
import os
import platform
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Dict

import casadi as ca

log = logging.getLogger("potgame.altro")

#: Compiler flags, tried in order (part of the cache key; see the module docstring).
CFLAGS = ("-O3", "-march=native", "-fPIC", "-shared")
PORTABLE_CFLAGS = ("-O2", "-fPIC", "-shared")
_warned = {"no_compiler": False}


def default_cache_dir() -> Path:
    """Where compiled ALTRO libraries are cached (see module docstring)."""
    env = os.environ.get("POTGAME_CACHE_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "potgame"


def find_compiler() -> str | None:
    """Path of a C compiler (``$CC``, ``gcc`` or ``cc``), or None."""
    for name in (os.environ.get("CC"), "gcc", "cc"):
        if name:
            path = shutil.which(name)
            if path:
                return path
    return None


def host_cpu() -> str:
    """This CPU's model name and feature flags (``/proc/cpuinfo``), or the platform."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        text = ""
    fields = {}
    for line in text.splitlines():
        name, _, value = line.partition(":")
        name = name.strip()
        if name in ("model name", "flags", "Features", "CPU part") and name not in fields:
            fields[name] = value.strip()
    return " | ".join(f"{k}: {v}" for k, v in sorted(fields.items())) or \
        f"{platform.machine()} {platform.processor()}"


#: The :class:`~.problem.AltroProblem` functions the horizon functions are built from.
STAGE_FUNCTIONS = ("f", "stage_cost", "term_cost", "stage_con", "term_con")
#: Options of :class:`casadi.CodeGenerator` (part of every key).
GENERATOR_OPTIONS = {"with_header": False}


def stage_functions(prob) -> Dict[str, ca.Function]:
    """The stage functions of ``prob`` (an AltroProblem), by attribute name."""
    return {name: getattr(prob, name) for name in STAGE_FUNCTIONS}


def structure_key(stage: Dict[str, ca.Function], horizon: int, flags=CFLAGS,
                  riccati: str = "unrolled") -> str:
    """Hash of one structure's library (hex, 20 chars); see the module docstring.

    Parameters
    ----------
    stage : dict name -> Function
        :func:`stage_functions` of the problem.
    horizon : int
        ``T``.
    flags : sequence of str
        Compiler flags; with ``-march=native`` the host CPU
        (:func:`host_cpu`) is part of the key.
    riccati : {"unrolled", "loops"}
        The backward pass's variant (:mod:`~.riccati`); ``loops`` also hashes
        ``riccati.c``.
    """
    return _key(_serialized(stage, horizon, riccati), flags)


def _serialized(stage: Dict[str, ca.Function], horizon: int,
                riccati: str = "unrolled") -> bytes:
    """The flag-independent part of a key."""
    from . import ilqr, riccati as loops
    body = [f"T={int(horizon)};{sorted(GENERATOR_OPTIONS.items())}".encode(),
            Path(ilqr.__file__).read_bytes()]
    if riccati != "unrolled":
        body += [f"riccati={riccati}".encode(), loops.SOURCE.read_bytes()]
    body += [name.encode() + stage[name].serialize().encode() for name in sorted(stage)]
    return b"".join(body)


def _key(serialized: bytes, flags) -> str:
    h = hashlib.sha256()
    h.update(ca.__version__.encode())
    h.update(" ".join(flags).encode())
    if "-march=native" in flags:
        h.update(host_cpu().encode())
    h.update(serialized)
    return h.hexdigest()[:20]


def library_path(root: Path, key: str) -> Path:
    """Where the library of ``key`` lives in cache directory ``root``."""
    return Path(root) / f"altro_{key}.so"


def load_library(path, riccati: str = "unrolled") -> Dict[str, ca.Function]:
    """The horizon functions of a compiled library, by role."""
    from .ilqr import function_names
    return {role: ca.external(name, str(path))
            for role, name in function_names(riccati).items()}


def compile_functions(prob, mode: str = "auto", cache_dir: str | os.PathLike | None = None,
                      riccati: str = "unrolled"):
    """The horizon functions of ``prob``: compiled, cached, building, or in the VM.

    Parameters
    ----------
    prob : AltroProblem
    mode : {"auto", "background", "off"}
        ``auto``: load the structure's library from the cache, else build it
        (waiting for the build) when a C compiler exists, else fall back to
        the VM with one log line; ``background``: the same, but an uncached
        structure's build is started and not waited for; ``off``: VM.
    cache_dir : path, optional
        Cache directory (default :func:`default_cache_dir`).
    riccati : {"auto", "unrolled", "loops"}
        ``SolverSettings.altro_riccati``: the backward pass's variant when
        compiled, chosen here (:func:`~.riccati.choose`); the virtual
        machine always runs ``unrolled``.

    Returns
    -------
    funcs : dict role -> Function, or None
        ``None`` only with ``background``: while the build runs (``job``),
        or when it could not even start (``job`` None, ``info["reason"]``).
    info : dict
        ``{"compiled": bool, "path": str or None, "cached": bool,
        "compile_time_s": float, "reason": str, "flags": str, "riccati":
        str}`` (``flags`` of the library in use, when compiled; ``riccati``
        the variant of the functions returned or being built).
    job : BuildJob or None
        The running build (``background`` only); pass its result to
        :func:`finish`.
    """
    from .riccati import choose
    cc = None if mode == "off" else find_compiler()
    riccati = choose(riccati, prob.nu, compiled=cc is not None)
    info = {"compiled": False, "path": None, "cached": False, "compile_time_s": 0.0,
            "reason": "", "flags": "", "riccati": riccati}
    if mode == "off":
        info["reason"] = "altro_codegen is off"
        return _vm(prob), info, None
    if cc is None:
        info["reason"] = "no C compiler found (gcc/cc)"
        if not _warned["no_compiler"]:
            log.warning("altro: no C compiler found (gcc/cc); running the solver functions "
                        "in CasADi's virtual machine (slower)")
            _warned["no_compiler"] = True
        return _vm(prob), info, None
    root = Path(cache_dir) if cache_dir else default_cache_dir()
    stage = stage_functions(prob)
    body = _serialized(stage, prob.T, riccati)     # serialise once for both keys
    candidates = [(flags, _key(body, flags)) for flags in (CFLAGS, PORTABLE_CFLAGS)]
    # a cached library of any candidate first (a compiler that rejects the
    # native flags would otherwise be retried on every start)
    for flags, key in candidates:
        lib = library_path(root, key)
        if lib.exists():
            info.update(compiled=True, cached=True, path=str(lib), flags=" ".join(flags))
            return load_library(lib, riccati), info, None
    from . import build
    try:
        job = build.BuildJob(stage, prob.T, root, cc, candidates, riccati)
    except OSError as e:                  # e.g. the cache directory cannot be made
        failed = {"ok": False, "reason": f"cannot start the build in {root}: {e}",
                  "compile_time_s": 0.0}
        if mode == "background":          # no blocking VM build: the caller stands in
            info["reason"] = f"compilation failed: {failed['reason']}"
            log.warning("altro: %s", info["reason"])
            return None, info, None
        return finish(prob, failed, info)
    if mode == "background":
        info["reason"] = "compiling in the background"
        return None, info, job
    return finish(prob, job.wait(), info)


def finish(prob, result: dict, info: dict):
    """``(funcs, info, None)`` of a finished :class:`~.build.BuildJob` ``result``.

    A failed build falls back to the VM (building the functions here) and
    logs why.
    """
    info = dict(info, compile_time_s=result["compile_time_s"])
    if result["ok"]:
        info.update(compiled=True, path=result["path"], flags=result["flags"], reason="")
        return load_library(result["path"], info["riccati"]), info, None
    info["reason"] = f"compilation failed: {result['reason']}"
    info["riccati"] = "unrolled"
    log.warning("altro: %s; using CasADi's virtual machine", info["reason"])
    return _vm(prob), info, None


def _vm(prob) -> Dict[str, ca.Function]:
    from .ilqr import build_functions
    return build_functions(prob)


def _build(funcs, key: str, root: Path, cc: str, lib: Path, flags=CFLAGS,
           sources=()) -> None:
    """Generate, compile (with the C files ``sources``) and atomically move the
    library into the cache."""
    root.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=root) as tmp:
        cname = f"altro_{key}.c"
        gen = ca.CodeGenerator(cname, dict(GENERATOR_OPTIONS))
        for f in funcs.values():
            gen.add(f)
        gen.generate(tmp + os.sep)
        tmp_lib = Path(tmp) / f"altro_{key}.so"
        cmd = [cc, *flags, str(Path(tmp) / cname), *map(str, sources), "-o", str(tmp_lib),
               "-lm"]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise RuntimeError(res.stderr)
        os.replace(tmp_lib, lib)            # atomic: concurrent builders are fine
