"""The compiled-function cache (``crabster_plan.model.compiled``): what a first run on a new machine does.

- a compile says so on stderr when announced (commands with progress lines), once: the second use loads it;
- a prefetch compiles on a spare core and the later compile of the same function waits for it instead of
  compiling again (one gcc run);
- the background -O1 upgrade is built from the C generated for the -O0 build (generated once), and gives the
  same bits.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from crabster_plan.model import compiled as cm


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("CRABSTER_PLAN_CACHE", str(tmp_path / "cache"))
    monkeypatch.delenv("CRABSTER_PLAN_NO_COMPILE", raising=False)
    monkeypatch.setattr(cm, "_loaded", {})
    monkeypatch.setattr(cm, "_inflight", {})
    if cm._compiler() is None:
        pytest.skip("no C compiler")
    return tmp_path / "cache"


def small_function(name: str, k: float = 3.0) -> ca.Function:
    x = ca.SX.sym("x", 3)
    return ca.Function(name, [x], [ca.sin(x) * k + ca.dot(x, x)])


def calls_of(monkeypatch, name: str) -> list:
    calls: list = []
    original = getattr(cm, name)

    def counted(*args, **kwargs):
        calls.append(args)
        return original(*args, **kwargs)

    monkeypatch.setattr(cm, name, counted)
    return calls


def test_a_compile_is_announced_once_and_cached(cache, capsys):
    f = small_function("announced")
    was = cm.announce_compiles(True)
    try:
        g = cm.compile_function(f, "the test function")
        first = capsys.readouterr().err
        cm._loaded.clear()  # a new process: the library is on disk now
        h = cm.compile_function(f, "the test function")
        second = capsys.readouterr().err
    finally:
        cm.announce_compiles(was)
    assert first == f"compiling the test function (once; cached in {cache})\n"
    assert second == ""
    x = np.array([0.1, -0.2, 0.3])
    assert np.array_equal(np.asarray(g(x)), np.asarray(f(x)))
    assert np.array_equal(np.asarray(h(x)), np.asarray(f(x)))
    assert len(list(cache.glob("*.so"))) == 1
    assert not [p for p in cache.iterdir() if p.is_dir()]  # no leftover build folders


def test_quiet_by_default(cache, capsys):
    cm.compile_function(small_function("quiet"))
    assert capsys.readouterr().err == ""


def test_prefetch_compiles_once_and_the_compile_waits_for_it(cache, monkeypatch):
    builds = calls_of(monkeypatch, "_build")
    f = small_function("prefetched", 2.0)
    cm.prefetch([f])
    cm.prefetch([f])  # already in flight: not a second build
    g = cm.compile_function(f)
    assert len(builds) == 1
    assert not cm._inflight
    x = np.array([0.4, 0.5, -0.6])
    assert np.array_equal(np.asarray(g(x)), np.asarray(f(x)))
    cm.prefetch([f])  # on disk: nothing to do
    assert len(builds) == 1


def test_prefetch_does_nothing_in_the_virtual_machine(cache, monkeypatch):
    monkeypatch.setenv("CRABSTER_PLAN_NO_COMPILE", "1")
    builds = calls_of(monkeypatch, "_build")
    cm.prefetch([small_function("vm")])
    assert builds == [] and not cm._inflight


def test_upgrade_is_built_from_the_same_c_and_gives_the_same_bits(cache, monkeypatch):
    monkeypatch.delenv("CRABSTER_PLAN_NO_UPGRADE", raising=False)
    generated = calls_of(monkeypatch, "_generate")
    f = small_function("upgraded", 5.0)
    (g,) = cm.compile_library([f], optimize="-O0", upgrade="-O1")
    assert len(generated) == 1
    up_key = f"{f.name()}_{cm._key([f], ('-O1', *cm.CFLAGS[1:]))}"
    deadline = time.monotonic() + 60
    while not (cache / f"{up_key}.so").exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert (cache / f"{up_key}.so").exists()
    while (cache / f"{up_key}.building").exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not list(cache.glob("*.c"))  # the background build removed its source
    cm._loaded.clear()
    (h,) = cm.compile_library([f], optimize="-O0", upgrade="-O1")  # the next run loads the -O1 build
    assert len(generated) == 1
    x = np.linspace(-2.0, 3.0, 3)
    assert np.asarray(h(x)).tobytes() == np.asarray(g(x)).tobytes() == np.asarray(f(x)).tobytes()


def test_a_library_built_without_its_upgrade_gets_it_on_a_later_run(cache, monkeypatch):
    """A run with upgrades off (the tests, CRABSTER_PLAN_NO_UPGRADE=1) leaves an -O0 library alone in the cache;
    the next run with upgrades on starts the -O1 build (else the library would stay at -O0 for good), and the
    run after loads it: the same bits."""
    f = small_function("left_at_O0", 6.0)
    monkeypatch.setenv("CRABSTER_PLAN_NO_UPGRADE", "1")
    (g,) = cm.compile_library([f], optimize="-O0", upgrade="-O1")
    up_key = f"{f.name()}_{cm._key([f], ('-O1', *cm.CFLAGS[1:]))}"
    assert not (cache / f"{up_key}.so").exists() and not (cache / f"{up_key}.building").exists()
    monkeypatch.delenv("CRABSTER_PLAN_NO_UPGRADE")
    cm._loaded.clear()
    cm.compile_library([f], optimize="-O0", upgrade="-O1")  # loads the -O0 build, starts the upgrade
    deadline = time.monotonic() + 60
    while not (cache / f"{up_key}.so").exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    while (cache / f"{up_key}.building").exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert (cache / f"{up_key}.so").exists()
    cm._loaded.clear()
    generated = calls_of(monkeypatch, "_generate")
    (h,) = cm.compile_library([f], optimize="-O0", upgrade="-O1")  # the -O1 build, nothing generated again
    assert generated == []
    x = np.linspace(-2.0, 3.0, 3)
    assert np.asarray(h(x)).tobytes() == np.asarray(g(x)).tobytes() == np.asarray(f(x)).tobytes()


def test_concurrent_compiles_of_one_library_run_one_gcc(cache, monkeypatch):
    """Two compiles of the same function at once (two commands, two test workers) wait for each other's lock: the
    second finds the library the first built."""
    import subprocess
    import threading

    runs = []
    real = subprocess.run

    def counted(cmd, *args, **kwargs):
        runs.append(cmd)
        return real(cmd, *args, **kwargs)

    monkeypatch.setattr(cm.subprocess, "run", counted)
    f = small_function("concurrent", 7.0)
    results = []

    def compile_it():
        results.append(cm.compile_function(f))

    threads = [threading.Thread(target=compile_it) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(runs) == 1 and len(results) == 2
    x = np.array([0.7, 0.1, -0.9])
    for g in results:
        assert np.asarray(g(x)).tobytes() == np.asarray(f(x)).tobytes()
    assert not list(cache.glob(".*.lock"))


def test_a_warm_load_by_source_key_skips_the_graph_and_gives_the_same_values(cache):
    built: list = []

    def build(k: float):
        built.append(k)
        return small_function("by_source", k)

    key = cm.source_key("test function", ("model", 3.0))
    g = cm.compile_by_source(key, lambda: build(3.0))
    assert built == [3.0] and cm.cached_by_source(key)
    cm._loaded.clear()  # a new process
    h = cm.compile_by_source(key, lambda: build(3.0))
    assert built == [3.0]  # loaded by the reference file, not built again
    x = np.array([0.3, -1.2, 2.5])
    # the closed form to rounding (numpy's own sin may differ from the C library's by an ulp on some CPUs),
    # CasADi's virtual machine on the same C library bit for bit
    np.testing.assert_allclose(np.asarray(g(x)).ravel(), np.sin(x) * 3.0 + x @ x, rtol=1e-15, atol=0)
    np.testing.assert_array_equal(np.asarray(g(x)).ravel(), np.asarray(small_function("by_source", 3.0)(x)).ravel())
    np.testing.assert_array_equal(np.asarray(h(x)).ravel(), np.asarray(g(x)).ravel())
    # another model description is another key: built, never served the first library
    other = cm.source_key("test function", ("model", 4.0))
    assert other != key and not cm.cached_by_source(other)
    f4 = cm.compile_by_source(other, lambda: build(4.0))
    assert built == [3.0, 4.0]
    np.testing.assert_allclose(np.asarray(f4(x)).ravel(), np.sin(x) * 4.0 + x @ x, rtol=1e-15)


def test_an_edit_of_the_package_sources_changes_every_source_key(cache, monkeypatch):
    key = cm.source_key("f", ("model",))
    monkeypatch.setattr(cm, "_source_hash", "0" * 64)  # what another version of the sources hashes to
    assert cm.source_key("f", ("model",)) != key


def test_a_reference_to_a_deleted_library_builds_again(cache):
    key = cm.source_key("deleted", 1)
    cm.compile_by_source(key, lambda: small_function("deleted"))
    for lib in cache.glob("deleted_*.so"):
        lib.unlink()
    cm._loaded.clear()
    built = []
    g = cm.compile_by_source(key, lambda: built.append(1) or small_function("deleted"))
    assert built == [1] and np.isfinite(float(g(np.ones(3))[0]))


def test_a_leg_models_source_key_is_its_description():
    from crabster_plan.model.hydrodynamics import RECOMMENDED, Quadrature
    from crabster_plan.model.leg_model import LegModel
    from crabster_plan.model.robot_file import load_robot

    rear = load_robot("problems/robots/cr6000_rear_leg.yaml")
    again = load_robot("problems/robots/cr6000_rear_leg.yaml")
    forward = load_robot("problems/robots/cr6000_forward_leg.yaml")
    key = LegModel(rear).source_key("fluid_torque")
    assert LegModel(again).source_key("fluid_torque") == key  # a second load of the file: the same key
    assert LegModel(again).source_key("inverse_dynamics") != key
    assert LegModel(forward).source_key("fluid_torque") != key
    assert LegModel(rear, quadrature=Quadrature("exact", 6)).source_key("fluid_torque") != key
    assert LegModel(rear, quadrature=RECOMMENDED, density=1000.0).source_key("fluid_torque") != key


def test_a_library_loads_by_source_key_without_its_derivative_graphs(cache, monkeypatch):
    """The NLP stages' derivative libraries (ocp/nlp.py): a second process loads them by the stage's source key,
    without building the derivative graphs, and takes the -O1 upgrade once it is in the cache."""
    monkeypatch.setenv("CRABSTER_PLAN_NO_UPGRADE", "1")
    stage = small_function("stage_src")
    built = []

    def build():
        built.append(1)
        x = ca.SX.sym("x", 3)
        return [stage, ca.Function("stage_src_grad", [x], [ca.gradient(ca.sumsqr(stage(x)), x)])]

    key = cm.source_key("derivatives", stage.serialize())
    first = cm.compile_library_by_source(key, build, optimize="-O0", upgrade="-O1")
    cm._loaded.clear()
    second = cm.compile_library_by_source(key, build, optimize="-O0", upgrade="-O1")
    assert built == [1] and [f.name() for f in second] == ["stage_src", "stage_src_grad"]
    x = np.array([0.1, 0.7, -0.4])
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(np.asarray(a(x)), np.asarray(b(x)))
    # the upgrade appears in the cache (as the background build would leave it): the next load takes it
    grad_unit = [f for f in build() if f.name() == "stage_src_grad"]
    up = cache / f"{cm._unit_key(grad_unit, ('-O1', *cm.CFLAGS[1:]))}.so"
    o0 = next(cache.glob("stage_src_grad_*.so"))
    up.write_bytes(o0.read_bytes())
    cm._loaded.clear()
    paths, external = [], ca.external
    monkeypatch.setattr(cm.ca, "external", lambda name, path: paths.append(path) or external(name, path))
    cm.compile_library_by_source(key, build, optimize="-O0", upgrade="-O1")
    assert str(up) in paths


def test_a_killed_background_build_leaves_no_marker_that_blocks_the_library(cache, monkeypatch):
    """A marker whose builder is gone (killed, a restart) is stale: it is removed and the next build's upgrade
    runs; a live builder's marker is respected (no second build of the same library)."""
    import subprocess

    monkeypatch.delenv("CRABSTER_PLAN_NO_UPGRADE", raising=False)
    cache.mkdir(parents=True, exist_ok=True)

    def up_marker(f: ca.Function) -> tuple[Path, Path]:
        key = f"{f.name()}_{cm._key([f], ('-O1', *cm.CFLAGS[1:]))}"
        return cache / f"{key}.building", cache / f"{key}.so"

    dead = subprocess.Popen(["true"])
    dead.wait()
    f = small_function("stale_marker", 7.0)
    marker, lib = up_marker(f)
    marker.write_text(str(dead.pid))
    cm.compile_library([f], optimize="-O0", upgrade="-O1")
    deadline = time.monotonic() + 60
    while not lib.exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert lib.exists()  # the stale marker did not stop the upgrade
    while cm.pending_builds(cache) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not marker.exists()

    g = small_function("live_marker", 8.0)
    marker, lib = up_marker(g)
    live = subprocess.Popen(["sleep", "30"])
    try:
        marker.write_text(str(live.pid))
        cm.compile_library([g], optimize="-O0", upgrade="-O1")
        assert cm.pending_builds(cache) == [marker]
        assert marker.read_text() == str(live.pid) and not lib.exists()  # not taken over
    finally:
        live.kill()
        live.wait()
    assert cm.pending_builds(cache) == [] and not marker.exists()  # its builder is gone: stale, removed


def test_the_thread_count_comes_from_the_environment_or_is_refused_in_one_line(monkeypatch):
    from crabster_plan.io.errors import InputError
    from crabster_plan.model.compiled import thread_count

    monkeypatch.setenv("CRABSTER_PLAN_THREADS", "3")
    assert thread_count() == 3
    for bad in ("0", "two", "-1"):
        monkeypatch.setenv("CRABSTER_PLAN_THREADS", bad)
        with pytest.raises(InputError, match="CRABSTER_PLAN_THREADS: expected a whole number >= 1"):
            thread_count()
    monkeypatch.delenv("CRABSTER_PLAN_THREADS")
    assert thread_count() == min(2, os.cpu_count() or 1)


# ---- common-subexpression elimination of the compiled model functions -----------------------------------------
def _states(f: ca.Function, n: int, seed: int) -> list[np.ndarray]:
    """``n`` random columns per input of ``f``: joint states within +-2 rad (rad/s, rad/s^2), flows and gravity
    within +-2 m/s (m/s^2), and the speed smoothing eps: 0 (the exact model) for half of them."""
    rng = np.random.default_rng(seed)
    args = [rng.uniform(-2, 2, (f.size1_in(i), n)) for i in range(f.n_in())]
    for i in range(f.n_in()):
        if f.name_in(i) == "eps":
            args[i][:, : n // 2] = 0.0
    return args


@pytest.mark.parametrize("robot_file, quadrature", [("cr6000_rear_leg", ("exact", 10)),
                                                     ("cr6000_forward_leg", ("gauss", 3)),
                                                     ("scara_paper", ("exact", 10))])
def test_shared_model_functions_are_smaller_and_give_the_same_bits(robot_file, quadrature):
    """What :func:`~crabster_plan.model.compiled.shared` compiles must give every output bit of the graph the
    NLPs and the virtual machine use (evaluated here in the VM, both, over states at rest and in a current):
    the functions of ``leg_model.SHARED`` and the simulation's right-hand side. And it must pay: fewer
    instructions."""
    from crabster_plan.model.hydrodynamics import Quadrature
    from crabster_plan.model.leg_model import SHARED, LegModel
    from crabster_plan.model.robot_file import load_robot
    from crabster_plan.motion.simulate import ode_function

    root = Path(__file__).resolve().parents[2]
    model = LegModel(load_robot(root / "problems" / "robots" / f"{robot_file}.yaml"), None, Quadrature(*quadrature))
    fs = [getattr(model, name) for name in SHARED] + [ode_function(model)]
    for k, f in enumerate(fs):
        g = cm.shared(f)
        assert g.n_instructions() < f.n_instructions(), f.name()
        args = _states(f, 2000, k)
        for a, b in zip(f.map(2000).call(args), g.map(2000).call(args), strict=True):
            a, b = np.asarray(a), np.asarray(b)
            assert np.all(np.isfinite(a)) and np.array_equal(a, b), f.name()


def test_a_leg_models_compiled_fluid_torque_is_the_shared_graph(cache):
    """``LegModel.compiled`` builds the library of a shared function from the shared graph (half the simulation's
    work, 11 % of the fluid torque's), and its numbers are the plain graph's to the bit."""
    from crabster_plan.model.hydrodynamics import Quadrature
    from crabster_plan.model.leg_model import LegModel
    from crabster_plan.model.robot_file import load_robot

    root = Path(__file__).resolve().parents[2]
    model = LegModel(load_robot(root / "problems" / "robots" / "scara_paper.yaml"), None, Quadrature("gauss", 3))
    assert model._to_compile("fluid_torque").n_instructions() < model.fluid_torque.n_instructions()
    args = _states(model.fluid_torque, 500, 7)
    native = model.batched("fluid_torque")(*args)
    plain = model.fluid_torque.map(500).call(args)
    for a, b in zip(native, plain, strict=True):
        assert np.array_equal(a, np.asarray(b))
