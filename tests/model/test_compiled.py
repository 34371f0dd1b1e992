"""The compiled-function cache (``crabster_plan.model.compiled``): what a first run on a new machine does.

- a compile says so on stderr when announced (commands with progress lines), once: the second use loads it;
- a prefetch compiles on a spare core and the later compile of the same function waits for it instead of
  compiling again (one gcc run);
- the background -O1 upgrade is built from the C generated for the -O0 build (generated once), and gives the
  same bits.
"""

from __future__ import annotations

import time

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
