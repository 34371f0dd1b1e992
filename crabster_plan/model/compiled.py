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
import shutil
import subprocess
import sys
import tempfile
import warnings
from pathlib import Path

import casadi as ca
import numpy as np

from crabster_plan.io.errors import InputError

# -ffp-contract=off: no fused multiply-adds, which gcc forms only when optimising and only on targets that
# have them (aarch64, or an -march with FMA): every optimisation level then rounds exactly like the CasADi
# virtual machine, so the -O0 and -O1 builds of one function and CRABSTER_PLAN_NO_COMPILE=1 give the same
# bits (checked on the stroke and planner libraries; tests/test_repeatability.py)
CFLAGS = ("-O2", "-fPIC", "-shared", "-fno-math-errno", "-ffp-contract=off")
_loaded: dict[str, str] = {}  # cache key -> loaded library path


def cache_dir() -> Path:
    return Path(os.environ.get("CRABSTER_PLAN_CACHE", Path.home() / ".cache" / "crabster_plan"))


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


def compile_function(f: ca.Function) -> ca.Function:
    """Native version of ``f`` (same name, inputs and outputs), from the disk cache when possible.

    Falls back, with a warning, to ``f`` itself when no C compiler is available.
    """
    return compile_library([f])[0]


def compile_library(fs: list[ca.Function], optimize: str = "-O2", upgrade: str | None = None) -> list[ca.Function]:
    """Native versions of the functions ``fs``, generated into one shared library, cached on disk.

    ``optimize`` is the compiler's optimisation flag. With ``upgrade`` (e.g. ``"-O1"``), a library built with
    that flag is used when the cache has it; otherwise the ``optimize`` build is used now and the upgrade is
    compiled by a detached background process for the next run. This is for huge straight-line functions
    (NLP Hessians): they compile in seconds at ``-O0`` but evaluate ~4x faster at ``-O1``, which gcc needs
    tens of seconds for. ``CRABSTER_PLAN_NO_UPGRADE=1`` disables the background builds. The two builds give
    bit-identical results (see :data:`CFLAGS`): which one a run gets changes its speed, never its numbers.
    """
    if os.environ.get("CRABSTER_PLAN_NO_COMPILE") == "1":
        return list(fs)
    if upgrade is not None:
        up_flags = (upgrade, *CFLAGS[1:])
        up_key = f"{fs[0].name()}_{_key(fs, up_flags)}"
        up_lib = cache_dir() / f"{up_key}.so"
        if up_lib.exists():
            _loaded[up_key] = str(up_lib)
            return [ca.external(g.name(), str(up_lib)) for g in fs]
    out = _compile(fs, (optimize, *CFLAGS[1:]))
    if upgrade is not None and os.environ.get("CRABSTER_PLAN_NO_UPGRADE") != "1":
        _spawn_upgrade(fs, up_flags, up_key)
    return out


def _generate(fs: list[ca.Function], folder: str, cname: str) -> None:
    gen = ca.CodeGenerator(cname, {"with_header": False})
    for g in fs:
        gen.add(g)
    gen.generate(folder + os.sep)


def _compiler() -> str | None:
    return os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")


def _spawn_upgrade(fs: list[ca.Function], flags: tuple[str, ...], key: str) -> None:
    folder = _ready_cache_dir()
    lock = folder / f"{key}.building"
    cc = _compiler()
    if cc is None or lock.exists():
        return
    lock.write_text(str(os.getpid()))
    src = folder / f"{key}.c"
    _generate(fs, str(folder), src.name)
    tmp = folder / f".{key}.so.tmp"
    # niced, so the run that spawned it (and the user's next commands) keep the cores
    nice = "nice -n 19 " if shutil.which("nice") else ""
    script = (f'{nice}"{cc}" {" ".join(flags)} "{src}" -o "{tmp}" -lm && mv "{tmp}" "{folder / (key + ".so")}"; '
              f'rm -f "{src}" "{tmp}" "{lock}"')
    subprocess.Popen(["sh", "-c", script], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                     stderr=subprocess.DEVNULL, start_new_session=True)


def _compile(fs: list[ca.Function], flags: tuple[str, ...]) -> list[ca.Function]:
    f = fs[0]
    key = f"{f.name()}_{_key(fs, flags)}"
    if key in _loaded:
        return [ca.external(g.name(), _loaded[key]) for g in fs]
    folder = cache_dir()
    lib = folder / f"{key}.so"
    if not lib.exists():
        cc = _compiler()
        if cc is None:
            warnings.warn("no C compiler found; using CasADi's virtual machine (slower)", stacklevel=3)
            return list(fs)
        _ready_cache_dir()
        with tempfile.TemporaryDirectory(dir=folder) as tmp:
            cname = f"{key}.c"
            _generate(fs, tmp, cname)
            tmp_lib = Path(tmp) / f"{key}.so"
            proc = subprocess.run([cc, *flags, str(Path(tmp) / cname), "-o", str(tmp_lib), "-lm"],
                                  capture_output=True, text=True)
            if proc.returncode != 0:
                warnings.warn(f"C compilation failed, using CasADi's virtual machine: {proc.stderr[:500]}",
                              stacklevel=3)
                return list(fs)
            os.replace(tmp_lib, lib)  # atomic: a concurrent run sees the old file or the complete new one
    _loaded[key] = str(lib)
    return [ca.external(g.name(), str(lib)) for g in fs]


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
        self.threads = threads or min(2, os.cpu_count() or 1)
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
    return {"python": sys.version.split()[0], "casadi": ca.__version__, "numpy": np.__version__}
