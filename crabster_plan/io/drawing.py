"""Figures drawn beside the work: :class:`Drawing` runs figure callables in forked child processes while the
command goes on (retiming, exporting, the next leg), and waits for them before the output folder is committed.

Why: a solve spends longer drawing its PNGs with matplotlib (1.5-2.5 s for the rear-leg swing on this 2-core
machine, mostly tick and text layout in Python) than solving, and the drawing needs nothing the rest of the run
produces. A forked child starts with the parent's memory (the arrays, the model, the problem: nothing is
pickled), so a figure callable runs there unchanged; the files it writes are the same bytes as when drawn in
the parent (``tests/io/test_drawing.py``).

Where ``fork`` is not available, or with one core, or with ``CRABSTER_PLAN_SERIAL_FIGURES=1``, the callables
run in the calling process, in order, at :meth:`Drawing.submit`.

Failures: a figure callable that raises makes :meth:`Drawing.join` raise :class:`FigureError` with the child's
traceback, so the output folder is not committed with figures missing. An exception or Ctrl-C in the parent
kills the children (``with Drawing() as draw:``); they write only into the run's temporary folder, which the
:class:`~crabster_plan.io.atomic.OutputFolder` then deletes.
"""

from __future__ import annotations

import importlib
import multiprocessing
import os
import sys
import threading
import traceback
from collections.abc import Callable
from typing import Any


class FigureError(RuntimeError):
    """A figure callable failed in its child process (the message holds the child's traceback)."""


def parallel_figures() -> bool:
    """Whether figures can be drawn in forked children here (fork available, two cores or more, not switched
    off by ``CRABSTER_PLAN_SERIAL_FIGURES=1``)."""
    return ("fork" in multiprocessing.get_all_start_methods() and (os.cpu_count() or 1) > 1
            and os.environ.get("CRABSTER_PLAN_SERIAL_FIGURES", "") in ("", "0"))


_importing: list[threading.Thread] = []


def import_early(*modules: str) -> None:
    """Start importing ``modules`` (the figure modules, toppra) in a thread now, while the caller builds and
    solves: CasADi and IPOPT release the GIL, so the imports (about 0.9 s for matplotlib and toppra) overlap the
    work instead of following it. Only where figures are drawn in children (:func:`parallel_figures`): the
    imports must be complete before a child is forked, and :meth:`Drawing.preload` and :meth:`Drawing.submit`
    wait for them."""
    if parallel_figures():
        thread = threading.Thread(target=_import_all, args=(modules,), name="imports", daemon=True)
        thread.start()
        _importing.append(thread)


def _import_all(modules: tuple[str, ...]) -> None:
    for name in modules:
        try:
            importlib.import_module(name)
        except Exception:  # noqa: BLE001 (imported again, and its error raised, where it is used)
            return


def _imports_done() -> None:
    while _importing:
        _importing.pop().join()


def _child(conn, fn: Callable[..., Any], args: tuple, kwargs: dict) -> None:
    try:
        fn(*args, **kwargs)
        conn.send(None)
    except BaseException:  # noqa: BLE001 (reported to the parent, which raises)
        conn.send(traceback.format_exc())
    finally:
        conn.close()


class Drawing:
    """Figure callables run beside the caller; see the module docstring.

    ``parallel`` None: :func:`parallel_figures`."""

    def __init__(self, parallel: bool | None = None) -> None:
        self.parallel = parallel_figures() if parallel is None else parallel
        self._running: list[tuple[Any, Any, str]] = []

    def preload(self, *modules: str) -> None:
        """Import ``modules`` now, before the first child is forked, when figures are drawn in children: each
        child then starts with them imported (matplotlib costs ~0.4 s per process), and a module the parent
        imports later anyway (toppra imports pyplot) costs the parent nothing more. In-process drawing imports
        them where they are used, as before."""
        if self.parallel:
            _imports_done()
            for name in modules:
                importlib.import_module(name)

    def submit(self, label: str, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> None:
        """Draw ``fn(*args, **kwargs)`` (it writes its own files); ``label`` names it in an error."""
        if not self.parallel:
            fn(*args, **kwargs)
            return
        _imports_done()  # never fork while another thread may hold an import lock
        # buffered output would be written a second time when the child exits
        sys.stdout.flush()
        sys.stderr.flush()
        ctx = multiprocessing.get_context("fork")
        recv, send = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=_child, args=(send, fn, args, kwargs), daemon=True, name=f"figures: {label}")
        proc.start()
        send.close()
        self._running.append((proc, recv, label))

    def join(self) -> None:
        """Wait for every submitted figure; raise :class:`FigureError` if any failed."""
        failed = []
        running, self._running = self._running, []
        for proc, recv, label in running:
            try:
                message = recv.recv()
            except EOFError:  # the child died without a word (killed, out of memory)
                proc.join()
                message = f"the figure process ended without a report (exit code {proc.exitcode})"
            finally:
                recv.close()
            proc.join()
            if message is not None:
                failed.append(f"{label}: {message}")
        if failed:
            raise FigureError("drawing the figures failed:\n" + "\n".join(failed))

    def kill(self) -> None:
        """Stop every figure still running (the run is abandoned)."""
        running, self._running = self._running, []
        for proc, recv, _ in running:
            if proc.is_alive():
                proc.kill()
            proc.join()
            recv.close()

    def __enter__(self) -> Drawing:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.join()
        else:
            self.kill()
