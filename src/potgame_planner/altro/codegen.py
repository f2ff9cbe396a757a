"""Compile the per-problem CasADi functions to C once, cache the shared library.

The ALTRO functions of one problem *structure* (agents, dynamics, costs,
constraints, horizon -- not the run-time data) are generated as one C file,
compiled with the system C compiler and loaded with :func:`casadi.external`.
The library is cached on disk under a key that hashes the functions'
serialisation, the CasADi version and the compiler flags, so a second
process (or a second OCP with the same structure) loads it in milliseconds.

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
import time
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


def structure_key(funcs: Dict[str, ca.Function], flags=CFLAGS) -> str:
    """Hash of the functions' serialisation, CasADi version, ``flags`` (hex, 20 chars).

    With ``-march=native`` in ``flags`` the host CPU (:func:`host_cpu`) is
    part of the key.
    """
    return _key(_serialized(funcs), flags)


def _serialized(funcs: Dict[str, ca.Function]) -> bytes:
    """The functions' names and serialisations (the flag-independent part of a key)."""
    return b"".join(name.encode() + funcs[name].serialize().encode() for name in sorted(funcs))


def _key(serialized: bytes, flags) -> str:
    h = hashlib.sha256()
    h.update(ca.__version__.encode())
    h.update(" ".join(flags).encode())
    if "-march=native" in flags:
        h.update(host_cpu().encode())
    h.update(serialized)
    return h.hexdigest()[:20]


def compile_functions(funcs: Dict[str, ca.Function], mode: str = "auto",
                      cache_dir: str | os.PathLike | None = None):
    """Compiled versions of ``funcs`` (or ``funcs`` themselves in the VM).

    Parameters
    ----------
    funcs : dict name -> Function
    mode : {"auto", "off"}
        ``auto``: compile (or load from the cache) when a C compiler exists,
        else fall back to the VM with one log line; ``off``: VM.
    cache_dir : path, optional
        Cache directory (default :func:`default_cache_dir`).

    Returns
    -------
    funcs : dict name -> Function
    info : dict
        ``{"compiled": bool, "path": str or None, "cached": bool,
        "compile_time_s": float, "reason": str, "flags": str}`` (``flags``
        of the library in use, when compiled).
    """
    info = {"compiled": False, "path": None, "cached": False, "compile_time_s": 0.0,
            "reason": "", "flags": ""}
    if mode == "off":
        info["reason"] = "altro_codegen is off"
        return funcs, info
    cc = find_compiler()
    if cc is None:
        info["reason"] = "no C compiler found (gcc/cc)"
        if not _warned["no_compiler"]:
            log.warning("altro: no C compiler found (gcc/cc); running the solver functions "
                        "in CasADi's virtual machine (slower)")
            _warned["no_compiler"] = True
        return funcs, info
    root = Path(cache_dir) if cache_dir else default_cache_dir()
    body = _serialized(funcs)                 # serialise once for both keys
    candidates = [(flags, _key(body, flags)) for flags in (CFLAGS, PORTABLE_CFLAGS)]
    # a cached library of any candidate first (a compiler that rejects the
    # native flags would otherwise be retried on every start)
    found = [(f, k) for f, k in candidates if (root / f"altro_{k}.so").exists()]
    errors = []
    if found:
        (flags, key), info["cached"] = found[0], True
    else:
        for flags, key in candidates:
            t0 = time.perf_counter()
            try:
                _build(funcs, key, root, cc, root / f"altro_{key}.so", flags)
            except (OSError, RuntimeError) as e:
                errors.append(f"{' '.join(flags)}: {str(e).strip()[:300]}")
                continue
            info["compile_time_s"] = time.perf_counter() - t0
            break
        else:
            info["reason"] = f"compilation failed: {'; '.join(errors)}"
            log.warning("altro: %s; using CasADi's virtual machine", info["reason"])
            return funcs, info
    lib = root / f"altro_{key}.so"
    out = {name: ca.external(f.name(), str(lib)) for name, f in funcs.items()}
    info.update(compiled=True, path=str(lib), flags=" ".join(flags))
    return out, info


def _build(funcs, key: str, root: Path, cc: str, lib: Path, flags=CFLAGS) -> None:
    """Generate, compile and atomically move the library into the cache."""
    root.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=root) as tmp:
        cname = f"altro_{key}.c"
        gen = ca.CodeGenerator(cname, {"with_header": False})
        for f in funcs.values():
            gen.add(f)
        gen.generate(tmp + os.sep)
        tmp_lib = Path(tmp) / f"altro_{key}.so"
        cmd = [cc, *flags, str(Path(tmp) / cname), "-o", str(tmp_lib), "-lm"]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise RuntimeError(res.stderr)
        os.replace(tmp_lib, lib)            # atomic: concurrent builders are fine
