"""Compile named CasADi functions to native code once, cache them on disk, and evaluate them in batches.

A function is generated to C, built with the system C compiler and loaded with ``ca.external``. The cache
key is a hash of the function's serialized graph, the CasADi version and the compiler flags, so a changed
model is never served a stale binary and a second run starts without compiling. Batches use ``map`` over
the compiled per-state function (never a JIT of a huge expanded map: gcc then takes minutes).

``CRABSTER_PLAN_CACHE`` sets the cache folder (default ``~/.cache/crabster_plan``);
``CRABSTER_PLAN_NO_COMPILE=1`` keeps the CasADi virtual machine instead (slower, no compiler needed).
"""

from __future__ import annotations

import hashlib
import os
import pickle
import shutil
import subprocess
import sys
import tempfile
import threading
import warnings
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

try:
    import fcntl
except ImportError:  # not on Windows: concurrent first runs may then compile the same library twice
    fcntl = None

import casadi as ca
import numpy as np

from crabster_plan.io.errors import InputError
from crabster_plan.io.versions import package_version

# -ffp-contract=off: no fused multiply-adds, which gcc forms only when optimising and only on targets that
# have them (aarch64, or an -march with FMA): every optimisation level then rounds exactly like the CasADi
# virtual machine, so the -O0 and -O1 builds of one function and CRABSTER_PLAN_NO_COMPILE=1 give the same
# bits (checked on the stroke and planner libraries; tests/test_repeatability.py).
# -fno-semantic-interposition: CasADi's C defines its helpers (casadi_sq, casadi_fmax, ...) as global functions;
# in a -fPIC library gcc must then assume another library may replace them, so it neither inlines them nor calls
# them directly: each ``x^2`` of the model was a call through the PLT (200 in the rear leg's exact fluid torque,
# whose batched evaluation took 1.8-2.0 µs a state on one core here instead of 1.33-1.42 µs with the flag). The
# flag changes no arithmetic (the same bits; tests/model/test_compiled.py); -O3 gained nothing more.
CFLAGS = ("-O2", "-fPIC", "-shared", "-fno-math-errno", "-ffp-contract=off", "-fno-semantic-interposition")
_loaded: dict[str, str] = {}  # cache key -> loaded library path


def shared(f: ca.Function) -> ca.Function:
    """``f`` after common-subexpression elimination (``ca.cse``; same name, inputs and outputs), for the
    functions that are compiled and evaluated in batches. An SX graph keeps each copy of an operation that the
    model builds in several places (the simulation's right-hand side computed the fluid torque twice, for the
    forward dynamics and for the drag power; the rotations and twists every strip uses), and the C generated
    from it evaluates each copy: shared, the rear leg's exact fluid torque takes 4,732 instructions instead of
    5,323, its dynamics' terms 8,027 instead of 9,299, the right-hand side 8,369 instead of 17,395.

    ``ca.cse`` also lets CasADi's constructors simplify what merging exposes (``x - (y + x)`` becomes ``-y``
    when the two ``x`` were copies), which changes bits wherever such terms cancel: in derivative graphs and in
    the inverse dynamics (a few outputs, <= 7e-16 relative), not in the fluid torque, the dynamics' terms, the
    added-flow loads or the simulation's right-hand side (their outputs are bit-identical,
    tests/model/test_compiled.py): only those are shared (:data:`~crabster_plan.model.leg_model.SHARED`), and
    the NLPs build on the functions as they are, so that the solves keep their bits. The compiled library and
    CasADi's virtual machine (``CRABSTER_PLAN_NO_COMPILE=1``) both evaluate the shared graph."""
    ins = f.sx_in()
    return ca.Function(f.name(), ins, ca.cse(f.call(ins)), f.name_in(), f.name_out())


def cache_dir() -> Path:
    return Path(os.environ.get("CRABSTER_PLAN_CACHE", Path.home() / ".cache" / "crabster_plan"))


def thread_count() -> int:
    """Threads of the batched evaluations and the NLPs' per-point derivative maps: ``CRABSTER_PLAN_THREADS``, or
    both cores (at most 2: more did not pay on these sizes). A campaign's and a study's worker processes are
    given 1, the cluster being the parallelism. The bits do not depend on it (each point is its own evaluation)."""
    raw = os.environ.get("CRABSTER_PLAN_THREADS")
    if raw is None:
        return min(2, os.cpu_count() or 1)
    try:
        n = int(raw)
    except ValueError:
        n = 0
    if n < 1:
        raise InputError(None, "CRABSTER_PLAN_THREADS", f"expected a whole number >= 1, got {raw!r}")
    return n


def _ready_cache_dir() -> Path:
    """The cache folder, created if needed; a place that cannot be a folder is an input error naming the
    variable (not a traceback from deep inside a solve)."""
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(None, "CRABSTER_PLAN_CACHE", f"expected a writable folder for the compiled-function "
                         f"cache, got {folder} ({exc.strerror})") from None
    return folder


def _key(fs: list[ca.Function], flags: tuple[str, ...]) -> str:
    h = hashlib.sha256()
    for f in fs:
        h.update(f.serialize().encode())
    h.update(ca.__version__.encode())
    h.update(" ".join(flags).encode())
    return h.hexdigest()[:20]


_announce = False  # progress lines for compiles (the command line turns them on unless --quiet)
_pool: ThreadPoolExecutor | None = None
_inflight: dict[str, Future] = {}  # cache key -> a prefetch compiling it now (gcc runs outside the GIL)
_lock = threading.Lock()


def announce_compiles(on: bool) -> bool:
    """Print a line on stderr before each compile (what, that it happens once, where the cache is); returns the
    previous setting. Off by default (library use, tests); the commands with progress lines turn it on."""
    global _announce
    previous, _announce = _announce, bool(on)
    return previous


def compile_function(f: ca.Function, label: str | None = None) -> ca.Function:
    """Native version of ``f`` (same name, inputs and outputs), from the disk cache when possible.

    Falls back, with a warning, to ``f`` itself when no C compiler is available.
    """
    return compile_library([f], label=label)[0]


# ---- warm loads without the symbolic graph -------------------------------------------------------------------
# A function's cache key is a hash of its serialised graph, so finding it in the cache means building the
# graph first: for the forward leg's exact model that is about a second of every warm run, for graphs the
# run never evaluates. A *source key* names the same library from what the graph is built from: the package's
# source files, the CasADi version, the flags, and the picklable description of the model (robot, leg,
# quadrature, water). A small reference file ``by_source/<source key>`` written after the first build (per
# function: its name, its library's key and its upgrade's) lets the next run load the library directly. Any
# edit of the package's sources changes every source key: the next run builds the graphs once, finds the
# libraries by their graph keys (no compile) and writes new references.
_source_hash: str | None = None


def _package_source_hash() -> str:
    global _source_hash
    if _source_hash is None:
        h = hashlib.sha256()
        root = Path(__file__).resolve().parents[1]
        for path in sorted(root.rglob("*.py")):
            h.update(str(path.relative_to(root)).encode())
            h.update(path.read_bytes())
        _source_hash = h.hexdigest()
    return _source_hash


def source_key(what: str, description: object) -> str:
    """The source key of the function ``what`` of the model ``description`` (picklable: equal descriptions
    pickle to equal bytes), see above."""
    h = hashlib.sha256(_package_source_hash().encode())
    h.update(ca.__version__.encode())
    h.update(" ".join(CFLAGS).encode())
    h.update(what.encode())
    h.update(pickle.dumps(description, protocol=4))
    return h.hexdigest()[:24]


def _reference(skey: str) -> Path:
    return cache_dir() / "by_source" / skey


def compile_by_source(skey: str, build: Callable[[], ca.Function], label: str | None = None) -> ca.Function:
    """:func:`compile_function` of ``build()``, loaded by its source key ``skey`` when an earlier run compiled
    it (``build`` is then not called)."""
    return compile_library_by_source(skey, lambda: [build()], label=label)[0]


def compile_library_by_source(skey: str, build: Callable[[], list[ca.Function]], optimize: str = "-O2",
                              upgrade: str | None = None, label: str | None = None) -> list[ca.Function]:
    """:func:`compile_library` of ``build()``, loaded by its source key ``skey`` when an earlier run compiled
    it (``build`` is then not called; the ``upgrade`` build is taken when it is in the cache)."""
    rows = _reference_rows(skey) if os.environ.get("CRABSTER_PLAN_NO_COMPILE") != "1" else None
    if rows:
        paths = [_upgraded(up) or _cached(key) for _name, key, up in rows]
        # a library still without its upgrade (and none building) is loaded through the graph once more, so that
        # compile_library starts the upgrade from its generated C
        stale = upgrade is not None and os.environ.get("CRABSTER_PLAN_NO_UPGRADE") != "1" and any(
            up != "-" and not _upgraded(up) and not _building(cache_dir() / f"{up}.building") for _n, _k, up in rows)
        if all(paths) and not stale:
            return [ca.external(name, path) for (name, _key, _up), path in zip(rows, paths, strict=True)]
    fs = build()
    out = compile_library(fs, optimize, upgrade, label)
    if out and out[0] is not fs[0]:  # compiled (not the virtual machine): remember where
        flags = (optimize, *CFLAGS[1:])
        up_flags = (upgrade, *CFLAGS[1:]) if upgrade is not None else None
        unit_of = {f.name(): unit for unit in _units(fs) for f in unit}
        lines = [f"{f.name()} {_unit_key(unit_of[f.name()], flags)} "
                 f"{_unit_key(unit_of[f.name()], up_flags) if up_flags else '-'}" for f in fs]
        ref = _reference(skey)
        ref.parent.mkdir(parents=True, exist_ok=True)
        tmp = ref.with_name(f".{ref.name}.{os.getpid()}")
        tmp.write_text("\n".join(lines) + "\n")
        os.replace(tmp, ref)
    return out


def _reference_rows(skey: str) -> list[tuple[str, str, str]] | None:
    """``(function name, library key, upgrade key or "-")`` of every function the reference ``skey`` names;
    None without a (well-formed) reference."""
    try:
        rows = [tuple(line.split()) for line in _reference(skey).read_text().splitlines()]
    except OSError:
        return None
    return rows if rows and all(len(r) == 3 for r in rows) else None


def _upgraded(up: str) -> str | None:
    """The upgrade build ``up`` (a library key, or "-" for none) when the cache has it."""
    lib = cache_dir() / f"{up}.so"
    return str(lib) if up != "-" and lib.exists() else None


def _present(key: str) -> bool:
    """The library of ``key`` is loaded, being prefetched or on disk (without waiting for a prefetch)."""
    return key in _loaded or key in _inflight or (cache_dir() / f"{key}.so").exists()


def cached_by_source(skey: str) -> bool:
    """Whether ``skey``'s libraries are in the cache (then :func:`compile_library_by_source` loads them without a
    build)."""
    rows = _reference_rows(skey)
    return rows is not None and all(_upgraded(up) or _present(key) for _name, key, up in rows)


def prefetch(fs: list[ca.Function], label: str | None = None) -> None:
    """Start compiling ``fs`` (as :func:`compile_function` would) in the background, niced, while the caller goes
    on: a command compiles what it needs after its solve while it builds and solves the NLP. A later
    :func:`compile_function` of the same function waits for it instead of compiling again. Nothing happens when
    the functions are cached, without a compiler, or with the virtual machine."""
    if os.environ.get("CRABSTER_PLAN_NO_COMPILE") == "1" or _compiler() is None:
        return
    global _pool
    for f in fs:
        key = _unit_key([f], CFLAGS)
        with _lock:
            if _present(key):
                continue
            if _pool is None:
                _pool = ThreadPoolExecutor(max_workers=max(1, (os.cpu_count() or 2) - 1),
                                           thread_name_prefix="crabster-compile")
            # the C is generated here, in the caller's thread (CasADi holds the GIL while generating)
            tmp = tempfile.mkdtemp(dir=_ready_cache_dir())
            _generate([f], tmp, f"{key}.c")
            _inflight[key] = _pool.submit(_build, tmp, key, CFLAGS, label or f.name(), True, True)


def compile_library(fs: list[ca.Function], optimize: str = "-O2", upgrade: str | None = None,
                    label: str | None = None) -> list[ca.Function]:
    """Native versions of the functions ``fs``, each in its own shared library, cached on disk; the ones not in
    the cache are compiled in parallel, one gcc per function on the available cores.

    ``optimize`` is the compiler's optimisation flag. With ``upgrade`` (e.g. ``"-O1"``), a library built with
    that flag is used when the cache has it; otherwise the ``optimize`` build is used now and the upgrade is
    compiled by a detached, niced background process for the next run, from the C generated for this build
    (generated once). This is for huge straight-line functions (NLP Hessians): they compile in seconds at
    ``-O0`` but evaluate ~4x faster at ``-O1``, which gcc needs tens of seconds for. The two builds give
    bit-identical results (see :data:`CFLAGS`; tests/test_repeatability.py): which one a run gets changes its
    speed, never its numbers. ``CRABSTER_PLAN_NO_UPGRADE=1`` disables the background builds. ``label`` names the
    functions in the progress line (:func:`announce_compiles`).
    """
    if os.environ.get("CRABSTER_PLAN_NO_COMPILE") == "1":
        return list(fs)
    flags = (optimize, *CFLAGS[1:])
    up_flags = (upgrade, *CFLAGS[1:]) if upgrade is not None else None
    units = _units(fs)
    libs: dict[int, str] = {}  # unit -> library path
    missing, stale = [], []
    upgrading = up_flags is not None and os.environ.get("CRABSTER_PLAN_NO_UPGRADE") != "1"
    for u, unit in enumerate(units):
        if up_flags is not None and (up_lib := _upgraded(_unit_key(unit, up_flags))):
            libs[u] = up_lib
            continue
        path = _cached(_unit_key(unit, flags))
        if path is not None:
            libs[u] = path
            # built without its upgrade (a run with CRABSTER_PLAN_NO_UPGRADE=1, e.g. the tests, or a build that was
            # killed): the upgrade is started now, else this library would stay at -O0 for good
            if upgrading and not _building(cache_dir() / f"{_unit_key(unit, up_flags)}.building"):
                stale.append(u)
        else:
            missing.append(u)
    if stale and _compiler() is not None:
        tmp = tempfile.mkdtemp(dir=_ready_cache_dir())
        try:
            for u in stale:
                _generate(units[u], tmp, f"{_unit_key(units[u], flags)}.c")
            _spawn_upgrade([(Path(tmp) / f"{_unit_key(units[u], flags)}.c", _unit_key(units[u], up_flags))
                            for u in stale], up_flags)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    if missing:
        if _compiler() is None:
            warnings.warn("no C compiler found; using CasADi's virtual machine (slower)", stacklevel=2)
            return list(fs)
        folder = _ready_cache_dir()
        tmp = tempfile.mkdtemp(dir=folder)
        try:
            keys = {u: _unit_key(units[u], flags) for u in missing}
            for u in missing:
                _generate(units[u], tmp, f"{keys[u]}.c")
            if _announce:
                print(f"compiling {label or units[missing[0]][0].name()} (once; cached in {folder})",
                      file=sys.stderr, flush=True)
            # the biggest first, so the longest gcc starts at once
            order = sorted(missing, key=lambda u: -os.path.getsize(Path(tmp) / f"{keys[u]}.c"))
            with ThreadPoolExecutor(max_workers=max(1, min(len(order), os.cpu_count() or 1))) as pool:
                built = dict(zip(order, pool.map(lambda u: _build(tmp, keys[u], flags), order), strict=True))
            if any(built[u] is None for u in missing):
                return list(fs)
            for u in missing:
                _loaded[keys[u]] = libs[u] = built[u]
            if upgrading:
                _spawn_upgrade([(Path(tmp) / f"{keys[u]}.c", _unit_key(units[u], up_flags)) for u in order],
                               up_flags)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    where = {f.name(): libs[u] for u, unit in enumerate(units) for f in unit}
    return [ca.external(f.name(), where[f.name()]) for f in fs]


def _units(fs: list[ca.Function]) -> list[list[ca.Function]]:
    """The translation units: one per function, except that ``jac_<name>`` goes with ``<name>`` (an external
    function finds its derivative by that name in its own library)."""
    names = {f.name() for f in fs}
    units: dict[str, list[ca.Function]] = {}
    for f in fs:
        base = f.name()[4:] if f.name().startswith("jac_") and f.name()[4:] in names else f.name()
        units.setdefault(base, []).append(f)
    return [sorted(u, key=lambda f: f.name().startswith("jac_")) for u in units.values()]


def _unit_key(unit: list[ca.Function], flags: tuple[str, ...]) -> str:
    return f"{unit[0].name()}_{_key(unit, flags)}"


def _cached(key: str) -> str | None:
    """The library of ``key``: loaded in this process, being prefetched (waits for it), or on disk; else None."""
    if key in _loaded:
        return _loaded[key]
    with _lock:
        pending = _inflight.get(key)
    if pending is not None:
        path = pending.result()
        with _lock:
            _inflight.pop(key, None)
        if path is not None:
            _loaded[key] = path
        return path
    lib = cache_dir() / f"{key}.so"
    if lib.exists():
        _loaded[key] = str(lib)
        return str(lib)
    return None


def _generate(fs: list[ca.Function], folder: str, cname: str) -> None:
    gen = ca.CodeGenerator(cname, {"with_header": False})
    for g in fs:
        gen.add(g)
    gen.generate(folder + os.sep)


def _compiler() -> str | None:
    return os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie, killed but not yet reaped by its parent, does not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: alive
        return True
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):  # no /proc (macOS): trust kill
        return True


def _building(marker: Path) -> bool:
    """Whether the background build of ``marker`` (``<key>.building``, holding the builder's process id) is
    still running. A marker whose process is gone (killed, the machine restarted) is removed: otherwise nothing
    would ever build that library again, and whoever waits for the builds would wait for nothing."""
    try:
        pid = int(marker.read_text().strip())
    except FileNotFoundError:
        return False
    except (OSError, ValueError):
        pid = None
    if pid is not None and _alive(pid):
        return True
    marker.unlink(missing_ok=True)
    return False


def pending_builds(folder: Path | None = None) -> list[Path]:
    """The markers of the background builds still running in the cache (``folder``: default :func:`cache_dir`);
    stale markers are removed (:func:`_building`)."""
    return [m for m in sorted((folder or cache_dir()).glob("*.building")) if _building(m)]


def _spawn_upgrade(sources: list[tuple[Path, str]], flags: tuple[str, ...]) -> None:
    """Compile the generated C files ``sources`` (path, library key) with ``flags`` one after another in one
    detached, niced process; the C files move into the cache folder first (generated once, for both builds)."""
    cc = _compiler()
    folder = cache_dir()
    # niced, so the run that spawned it (and the user's next commands) keep the cores
    nice = "nice -n 19 " if shutil.which("nice") else ""
    steps, locks = [], []
    for src, key in sources:
        lock = folder / f"{key}.building"
        if cc is None or _building(lock) or (folder / f"{key}.so").exists():
            continue
        lock.write_text(str(os.getpid()))  # this process until the builder exists, then the builder
        locks.append(lock)
        kept = folder / f"{key}.c"
        os.replace(src, kept)
        tmp = folder / f".{key}.so.tmp"
        steps.append(f'{nice}"{cc}" {" ".join(flags)} "{kept}" -o "{tmp}" -lm && mv "{tmp}" '
                     f'"{folder / (key + ".so")}"; rm -f "{kept}" "{tmp}" "{lock}"')
    if steps:
        proc = subprocess.Popen(["sh", "-c", "; ".join(steps)], stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        for lock in locks:
            if lock.exists():  # not yet removed by a build that already finished
                lock.write_text(str(proc.pid))


def _build(tmp: str, key: str, flags: tuple[str, ...], label: str | None = None, remove: bool = False,
           niced: bool = False) -> str | None:
    """gcc on ``tmp/<key>.c`` into the cache as ``<key>.so`` (atomically); the library path, or None with a
    warning when the compiler fails. ``label``: announce it (prefetches; a library announces itself once);
    ``remove``: delete ``tmp`` afterwards; ``niced``: at low priority (a prefetch leaves the cores to the
    compiles the command waits for)."""
    folder = cache_dir()
    lib = folder / f"{key}.so"
    try:
        # one compile per library across processes: a second command (or test worker) that needs the same
        # library while the first compiles it waits for it instead of running the same gcc
        with open(folder / f".{key}.lock", "w") as lock:
            if fcntl is not None:
                fcntl.flock(lock, fcntl.LOCK_EX)
            if lib.exists():
                return str(lib)
            if _announce and label is not None:
                print(f"compiling {label} (once; cached in {folder})", file=sys.stderr, flush=True)
            tmp_lib = Path(tmp) / f"{key}.so"
            nice = ["nice", "-n", "10"] if niced and shutil.which("nice") else []
            proc = subprocess.run([*nice, _compiler() or "cc", *flags, str(Path(tmp) / f"{key}.c"), "-o",
                                   str(tmp_lib), "-lm"], capture_output=True, text=True)
            if proc.returncode != 0:
                warnings.warn(f"C compilation failed, using CasADi's virtual machine: {proc.stderr[:500]}",
                              stacklevel=3)
                return None
            os.replace(tmp_lib, lib)  # atomic: a concurrent run sees the old file or the complete new one
            return str(lib)
    finally:
        if lib.exists():
            (folder / f".{key}.lock").unlink(missing_ok=True)
        if remove:
            shutil.rmtree(tmp, ignore_errors=True)


class Batched:
    """Evaluate a per-state function on many states: inputs are arrays with one column per state.

    Inputs that do not vary (1-D arrays or scalars) are broadcast. For each batch size a ``map`` of the
    function is built once, with CasADi's zero-copy buffer interface: numpy arrays are bound to its inputs
    and outputs, so a call costs the native evaluation plus one copy in and out (no DM conversion, which
    otherwise costs more than the model itself).
    """

    _MAX_SIZES = 8

    def __init__(self, f: ca.Function, threads: int | None = None) -> None:
        self.f = f
        self.threads = threads or thread_count()
        self._plans: dict[int, tuple] = {}

    def _plan(self, n: int) -> tuple:
        plan = self._plans.get(n)
        if plan is None:
            if len(self._plans) >= self._MAX_SIZES:
                self._plans.pop(next(iter(self._plans)))
            # Threads only pay for themselves on large batches.
            g = self.f if n == 1 else self.f.map(n, "thread", self.threads) if n >= 256 else self.f.map(n)
            buf, ev = g.buffer()
            ins = [np.zeros(g.nnz_in(i)) for i in range(g.n_in())]
            outs = [np.zeros(g.nnz_out(i)) for i in range(g.n_out())]
            for i, a in enumerate(ins):
                buf.set_arg(i, memoryview(a))
            for i, a in enumerate(outs):
                buf.set_res(i, memoryview(a))
            in_views = [a.reshape(self.f.size1_in(i), n, order="F") for i, a in enumerate(ins)]
            out_views = [a.reshape(self.f.size1_out(i), n, order="F") for i, a in enumerate(outs)]
            plan = (buf, ev, in_views, out_views)
            self._plans[n] = plan
        return plan

    def __call__(self, *args) -> list[np.ndarray]:
        """Outputs as arrays (rows x N), one column per state."""
        if len(args) != self.f.n_in():
            raise ValueError(f"{self.f.name()} takes {self.f.n_in()} inputs, got {len(args)}")
        arrs = []
        n = 1
        for i, a in enumerate(args):
            arr = np.asarray(a, dtype=float)
            rows = self.f.size1_in(i)
            arr = arr.reshape(rows, 1) if arr.ndim <= 1 else arr
            if arr.shape[0] != rows:
                raise ValueError(f"input {self.f.name_in(i)} needs {rows} rows, got shape {arr.shape}")
            arrs.append(arr)
            n = max(n, arr.shape[1])
        _buf, ev, in_views, out_views = self._plan(n)
        for view, arr in zip(in_views, arrs, strict=True):
            view[...] = arr  # broadcasts a single column over the batch
        ev()
        return [v.copy() for v in out_views]


def version_info() -> dict[str, str]:
    """The versions a result depends on: Python, CasADi, NumPy and this package (every record and benchmark
    carries them; a campaign's table shows them per case)."""
    return {"python": sys.version.split()[0], "casadi": ca.__version__, "numpy": np.__version__,
            "crabster_plan": package_version()}
