"""The ``loops`` backward pass (altro/riccati.py, riccati.c) against the unrolled one.

Both variants compute the same Riccati recursion; the properties checked:
the same gains, expected decrease and smallest pivot on the same data (also
with an indefinite ``Q_uu + rho I``, which the solver must detect), the same
solutions and certificates, the variant choice, its cache key, and the
fallback when the C recursion does not compile.
"""
import copy
import ctypes
import logging

import numpy as np
import pytest

from potgame_planner import PotentialOCP, SolverSettings
from potgame_planner.altro import codegen, riccati
from potgame_planner.altro.ilqr import RICCATI_VARIANTS
from potgame_planner.certificate import EquilibriumCertifier
from potgame_planner.examples import circle_swap

needs_compiler = pytest.mark.skipif(
    codegen.find_compiler() is None,
    reason="the loops variant is compiled code; without a C compiler only the unrolled "
           "one (in the VM) exists, tested in test_altro")
pytestmark = needs_compiler
DATA = ("X", "U", "P", "PT", "Lam", "Mu", "S", "LamT", "MuT", "ST", "Xr", "Ur", "W")
OUTPUTS = ("L", "Y", "y", "dV", "pmin")


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return str(tmp_path_factory.mktemp("riccati_cache"))


def _pair(game, cache_dir, base=None):
    """The same game as an OCP with each Riccati variant."""
    out = {}
    for variant in RICCATI_VARIANTS:
        s = copy.deepcopy(base) if base is not None else SolverSettings()
        s.backend, s.altro_cache_dir, s.altro_riccati = "altro", cache_dir, variant
        s.validate()
        out[variant] = PotentialOCP(game, s)
        assert out[variant].backend.codegen["riccati"] == variant
        assert out[variant].backend.ws.riccati == variant
    return out


@pytest.fixture(scope="module")
def six_unicycles(cache_dir):
    game, x0, goals = circle_swap(6, 20, 1.5)
    return game, x0, goals, _pair(game, cache_dir)


def _backward_outputs(ocp, rho):
    ws = ocp.backend.ws
    ws.rho[0] = rho
    ocp.backend.fns["backward"]()
    return {k: getattr(ws, k).copy() for k in OUTPUTS}


@pytest.mark.parametrize("rho", [0.0, 1e-2])
def test_both_variants_compute_the_same_backward_pass(six_unicycles, rho):
    """At a solution (active pair rows, nonlinear dynamics) and at a perturbed point."""
    game, x0, goals, ocps = six_unicycles
    loops, unrolled = ocps["loops"], ocps["unrolled"]
    assert loops.solve(x0, goals).success
    wl, wu = loops.backend.ws, unrolled.backend.ws
    rng = np.random.default_rng(3)
    for perturb in (0.0, 0.05):
        for name in DATA:
            getattr(wu, name)[...] = getattr(wl, name)
        wu.U[...] += perturb * rng.standard_normal(wu.U.shape)
        wl.U[...] = wu.U
        a, b = _backward_outputs(loops, rho), _backward_outputs(unrolled, rho)
        assert np.abs(wl.Lam).max() > 0            # some constraint rows are active
        for k in OUTPUTS:
            scale = max(1.0, np.abs(b[k]).max())
            assert np.abs(a[k] - b[k]).max() <= 1e-9 * scale, k


def test_an_indefinite_q_uu_is_detected_by_both(six_unicycles):
    """A negative regularisation makes ``Q_uu + rho I`` indefinite: the smallest pivot
    is what tells the iLQR loop to raise ``rho``."""
    game, x0, goals, ocps = six_unicycles
    loops, unrolled = ocps["loops"], ocps["unrolled"]
    for name in DATA:
        getattr(unrolled.backend.ws, name)[...] = getattr(loops.backend.ws, name)
    a, b = _backward_outputs(loops, -1e4), _backward_outputs(unrolled, -1e4)
    assert a["pmin"][0] < 0 and b["pmin"][0] < 0
    assert a["pmin"][0] == pytest.approx(b["pmin"][0], rel=1e-9)


def test_both_variants_find_the_same_certified_equilibrium(rod_two_humans, cache_dir,
                                                           check_rod):
    """The rod pair among people: equality rows (the rod), keep-outs, input bounds."""
    game = rod_two_humans.game()
    ocps = _pair(game, cache_dir, rod_two_humans.solver)
    sols = {v: o.solve(rod_two_humans.x0, rod_two_humans.goals) for v, o in ocps.items()}
    assert all(s.success for s in sols.values())
    check_rod(game, sols["loops"])
    assert np.allclose(sols["loops"].w, sols["unrolled"].w, atol=1e-6)
    cert = EquilibriumCertifier(game, rod_two_humans.solver).certify(
        sols["loops"], rod_two_humans.x0, rod_two_humans.goals)
    assert cert.certified, cert


def test_auto_picks_loops_for_many_inputs_and_unrolled_in_the_vm():
    n = riccati.LOOPS_FROM_NU
    assert riccati.choose("auto", n, compiled=True) == "loops"
    assert riccati.choose("auto", n - 1, compiled=True) == "unrolled"
    assert riccati.choose("unrolled", 100, compiled=True) == "unrolled"
    assert riccati.choose("loops", 2, compiled=True) == "loops"
    for setting in ("auto", "loops", "unrolled"):       # the VM has only the unrolled pass
        assert riccati.choose(setting, 100, compiled=False) == "unrolled"


def test_variants_and_the_c_source_are_part_of_the_key(monkeypatch, tmp_path):
    game, _, _ = circle_swap(2, 10, 1.0)
    prob = PotentialOCP(game, SolverSettings(backend="altro", altro_codegen="off")).backend.prob
    stage = codegen.stage_functions(prob)
    unrolled = codegen.structure_key(stage, prob.T, riccati="unrolled")
    loops = codegen.structure_key(stage, prob.T, riccati="loops")
    assert unrolled != loops
    edited = tmp_path / "riccati.c"
    edited.write_text(riccati.SOURCE.read_text() + "\n/* edited */\n")
    monkeypatch.setattr(riccati, "SOURCE", edited)
    assert codegen.structure_key(stage, prob.T, riccati="loops") != loops
    assert codegen.structure_key(stage, prob.T, riccati="unrolled") == unrolled


def test_a_recursion_that_does_not_compile_falls_back_to_the_vm(monkeypatch, tmp_path,
                                                                caplog):
    broken = tmp_path / "riccati.c"
    broken.write_text("this is not C\n")
    monkeypatch.setattr(riccati, "SOURCE", broken)
    game, x0, goals = circle_swap(2, 10, 1.0)
    settings = SolverSettings(backend="altro", altro_riccati="loops",
                              altro_cache_dir=str(tmp_path / "cache"))
    with caplog.at_level(logging.WARNING, logger="potgame.altro"):
        ocp = PotentialOCP(game, settings)
    info = ocp.backend.codegen
    assert not info["compiled"] and info["riccati"] == "unrolled"
    assert "compilation failed" in info["reason"] and "virtual machine" in caplog.text
    assert ocp.backend.ws.riccati == "unrolled"
    assert ocp.solve(x0, goals).success


def test_the_library_exports_the_recursion(six_unicycles):
    game, x0, goals, ocps = six_unicycles
    lib = ctypes.CDLL(ocps["loops"].backend.codegen["path"])
    lib.potgame_riccati_work.restype = ctypes.c_long
    nx, nu = ocps["loops"].backend.prob.nx, ocps["loops"].backend.prob.nu
    assert lib.potgame_riccati_work(nx, nu) >= 4 * nx * nx + 3 * nx * nu
