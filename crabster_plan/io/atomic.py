"""Atomic output: files and whole output folders, and the rest of the run discipline of the commands.

- :func:`write_atomic`: write to a temporary file in the target folder, then rename over the target. A reader
  (or a crash) never sees a half-written file, and an existing output is replaced only by a complete new one.
- :class:`OutputFolder`: one run, one output folder, replaced in one step on success (see below).
- :func:`run_several`: several problems of one task into one output folder with a summary, one transaction.
- :func:`write_files_atomic`: several files (a benchmark's) as one unit.
- :func:`raise_if_interrupt`, :func:`check_ipopt_interrupt`: Ctrl-C that CasADi or IPOPT turned into an error
  or a solver status becomes the KeyboardInterrupt it was (the CLI: exit 130, "crabster-plan: interrupted").
- :func:`phase`: the one-line progress messages on stderr.
"""

from __future__ import annotations

import os
import shutil
import signal
import sys
import tempfile
import threading
from collections.abc import Callable, Sequence
from fnmatch import fnmatch
from pathlib import Path
from typing import TypeVar

from crabster_plan.io.errors import CrabsterError, InputError

_Run = TypeVar("_Run")


def write_atomic(path: str | Path, writer: Callable[[Path], None]) -> Path:
    """Call ``writer(tmp_path)`` to produce the file, then move it to ``path`` atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    # mkstemp creates 0600; outputs are ordinary files, so honour the umask like open() would
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        writer(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_text_atomic(path: str | Path, text: str) -> Path:
    return write_atomic(path, lambda p: p.write_text(text, encoding="utf-8"))


# ---- one run, one output folder -----------------------------------------------------------------------------
# The run discipline of every command that writes a folder (solve, retime, compare, stroke, postures):
#
# 1. ``OutputFolder(DIR, ...)`` before any work: DIR must be absent, empty, or an earlier output of the same
#    command (only file names that command writes); anything else is refused with exit 2, so that `-o .` or a
#    folder of one's own files is never replaced;
# 2. everything is computed, then written into a hidden temporary sibling ``.DIR.tmp-<pid>`` (``with folder as
#    tmp:``);
# 3. on a clean exit from the ``with`` block the temporary folder replaces DIR in one rename (the previous DIR
#    is moved aside first and deleted after: it is *replaced only on success*, no ``DIR.previous`` is kept);
#    on any exception, KeyboardInterrupt included, the temporary folder is deleted and DIR stays byte-identical.
#
# A run that fails verification is a complete run of its own: it is committed (only its files, e.g.
# ``trajectory_UNVERIFIED.*``) and the command exits 3 after the commit. A solver failure or an interrupt
# commits nothing.


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


class _DeferInterrupt:
    """Hold SIGINT back for the few renames of a commit; deliver it (KeyboardInterrupt) right after."""

    def __enter__(self):
        self.pending = False
        self.previous = None
        if threading.current_thread() is threading.main_thread():
            def hold(signum, frame):
                self.pending = True

            self.previous = signal.signal(signal.SIGINT, hold)
        return self

    def __exit__(self, *exc):
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
        if self.pending and exc[0] is None:
            raise KeyboardInterrupt
        return False


class OutputFolder:
    """The output folder of one run, written as one transaction (see the comment above).

    ``files``: name patterns (``fnmatch``) of the files the command writes at the top of the folder;
    ``folders``: name patterns of its subfolders; ``markers``: file names of which an earlier output must hold
    one (besides only owned names) to be replaced; ``command``: for the message.

    ``with OutputFolder(path, ...) as tmp:`` yields the temporary folder to write into.
    """

    def __init__(self, path: str | Path, files: tuple[str, ...] = ("*",), folders: tuple[str, ...] = (),
                 markers: tuple[str, ...] = (), command: str = "this command") -> None:
        self.path = Path(path)
        self.files, self.folders, self.markers, self.command = files, folders, markers, command
        target = self.path.resolve() if self.path.is_symlink() else self.path.absolute()
        self.target = target
        self._recover()
        if target.exists() and not target.is_dir():
            raise InputError(str(self.path), None, "expected an output folder; this is a file")
        if target.is_dir():
            entries = sorted(target.iterdir())
            foreign = [e.name for e in entries if not self._owned(e)]
            if foreign:
                raise InputError(str(self.path), None, f"holds {foreign[0]!r}, which crabster-plan {command} does "
                                 "not write: refusing to replace this folder; choose a new or empty output folder")
            if entries and self.markers and not any((target / m).is_file() for m in self.markers):
                raise InputError(str(self.path), None, f"is not an output folder of crabster-plan {command} (no "
                                 f"{' or '.join(self.markers)}): refusing to replace it; choose a new or empty "
                                 "output folder")
        parent = target.parent
        while not parent.exists() and parent != parent.parent:
            parent = parent.parent
        if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
            raise InputError(str(self.path), None, f"cannot create the output folder here ({parent} is not a "
                             "writable folder)")
        self.tmp = target.parent / f".{target.name}.tmp-{os.getpid()}"

    def _recover(self) -> None:
        """A run killed outright (SIGKILL, power) between the two renames of its commit left the previous folder
        as ``.DIR.old-<pid>`` and no DIR: put it back. Old folders beside a DIR are deleted."""
        parent, name = self.target.parent, self.target.name
        if not parent.is_dir():
            return
        for old in sorted(parent.glob(f".{name}.old-*")):
            pid = old.name.rsplit("-", 1)[-1]
            if not pid.isdigit() or _pid_alive(int(pid)):
                continue
            if not self.target.exists():
                os.rename(old, self.target)
            else:
                shutil.rmtree(old, ignore_errors=True)

    def _owned(self, entry: Path) -> bool:
        if entry.name.startswith(".") and entry.is_file():  # leftover of a killed atomic write: ".NAME.xxxx"
            return any(fnmatch(entry.name[1:], p + ".*") for p in self.files)
        pats = self.folders if entry.is_dir() else self.files
        return any(fnmatch(entry.name, p) for p in pats)

    def __enter__(self) -> Path:
        parent = self.target.parent
        parent.mkdir(parents=True, exist_ok=True)
        # temporary folders of runs that were killed (not interrupted: those clean up)
        for stale in parent.glob(f".{self.target.name}.tmp-*"):
            pid = stale.name.rsplit("-", 1)[-1]
            if pid.isdigit() and int(pid) != os.getpid() and not _pid_alive(int(pid)):
                shutil.rmtree(stale, ignore_errors=True)
        if self.tmp.exists():
            shutil.rmtree(self.tmp)
        self.tmp.mkdir()
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            return False
        try:
            self.commit()
        except BaseException:
            shutil.rmtree(self.tmp, ignore_errors=True)
            raise
        return False

    def commit(self) -> Path:
        """Move the temporary folder into place: the previous folder (if any) is replaced in one step."""
        old = self.target.parent / f".{self.target.name}.old-{os.getpid()}"
        check_interrupted()  # a Ctrl-C swallowed during the run: never commit it
        with _DeferInterrupt():
            had_old = self.target.exists()
            if had_old:
                os.rename(self.target, old)
            try:
                os.rename(self.tmp, self.target)
            except BaseException:
                if had_old:
                    os.rename(old, self.target)
                raise
        if had_old:
            shutil.rmtree(old, ignore_errors=True)
        return self.path


def run_several(command: str, problem_paths: Sequence[str], names: Sequence[str], out_dir: str,
                run_one: Callable[[str, str, str], _Run],
                write_summary: Callable[[list[_Run], Path, str, list[str]], Path],
                intervals: int | None = None) -> Path:
    """``crabster-plan COMMAND`` on several problems: ``run_one(path, folder, shown_folder)`` for each problem file
    (``names`` their problems' names, read and checked by the caller before any work) into ``out_dir/<name>/``,
    then ``write_summary(runs, folder, command_line, failures)`` writes ``summary.md`` (and ``summary.csv``) from
    the runs that returned, naming the failures. Every problem is attempted; the first failure
    (:class:`~crabster_plan.io.errors.CrabsterError`) is raised after the summary is written. Returns
    ``out_dir``'s summary.

    ``out_dir`` as a whole is one transaction (:class:`OutputFolder`): it then holds exactly this run (the problems'
    folders, an UNVERIFIED one included, and a summary naming the failures) and replaces the previous folder in one
    step; when no problem got as far as its folder (solver failures), or on an error or Ctrl-C, the previous folder
    stays byte-identical. ``intervals`` (an ``--intervals`` override) is named in the command line the summary
    gives to regenerate it."""
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise InputError(None, "problems", f"problems with distinct names (two are named {dup!r}: their folders "
                         "would collide)")
    folder = OutputFolder(out_dir, files=("summary.md", "summary.csv"), folders=("*",), markers=("summary.md",),
                          command=command)
    runs, failures = [], []
    cmd = f"crabster-plan {command} " + " ".join(problem_paths) + f" -o {out_dir}"
    if intervals is not None:
        cmd += f" --intervals {intervals}"
    with folder as tmp:
        for path, name in zip(problem_paths, names, strict=True):
            try:
                runs.append(run_one(path, str(tmp / name), str(Path(out_dir) / name)))
            except CrabsterError as exc:
                failures.append(exc)
                print(f"crabster-plan: {exc}", file=sys.stderr)
        if not any((tmp / name).exists() for name in names):
            raise failures[0]  # nothing to commit: the previous folder stays as it was
        summary = write_summary(runs, tmp, cmd, [str(e) for e in failures])
    if failures:
        raise failures[0]
    return Path(out_dir) / summary.name


def write_files_atomic(texts: dict[Path, str]) -> list[Path]:
    """Write several text files as one unit: all are written to temporary files first, then renamed into place
    together (SIGINT held back for the renames), so a failure or Ctrl-C leaves every one of them as it was."""
    tmps: dict[Path, Path] = {}
    try:
        for path, text in texts.items():
            path = Path(path)
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
            os.close(fd)
            tmps[path] = Path(tmp)
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
            Path(tmp).write_text(text, encoding="utf-8")
        with _DeferInterrupt():
            for path, tmp in tmps.items():
                os.replace(tmp, path)
    finally:
        for tmp in tmps.values():
            tmp.unlink(missing_ok=True)
    return list(tmps)


# ---- interrupts inside CasADi, progress lines -------------------------------------------------------------------
def raise_if_interrupt(exc: BaseException) -> None:
    """CasADi turns a Ctrl-C inside its C++ code into ``RuntimeError("... KeyboardInterrupt")``; re-raise it as
    the KeyboardInterrupt it is (call in every ``except RuntimeError`` around CasADi)."""
    if isinstance(exc, KeyboardInterrupt) or "KeyboardInterrupt" in str(exc):
        raise KeyboardInterrupt from None


def check_ipopt_interrupt(stats: dict) -> None:
    """IPOPT stops with ``User_Requested_Stop`` when Ctrl-C arrives in an iteration callback (our callbacks
    never ask it to stop): that is an interrupt, not a solver failure."""
    if stats.get("return_status") == "User_Requested_Stop":
        raise KeyboardInterrupt


class _NotingSigint:
    """While active (main thread only), a Ctrl-C first calls :meth:`noted`, then the handler that was there."""

    def __enter__(self):
        self.previous = None
        if threading.current_thread() is threading.main_thread():
            prev = signal.getsignal(signal.SIGINT)
            if callable(prev):
                def note(signum, frame):
                    self.noted()
                    prev(signum, frame)

                self.previous = prev
                signal.signal(signal.SIGINT, note)
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
        if self.take() and exc_type is not KeyboardInterrupt:  # also when the swallowed Ctrl-C became an error
            raise KeyboardInterrupt from None
        return False


class watch_interrupts(_NotingSigint):  # noqa: N801 (used like a function: ``with watch_interrupts():``)
    """Around a CasADi/IPOPT call: a Ctrl-C inside it may come back as a solver status
    (``NonIpopt_Exception_Thrown`` when it hit a function evaluation, ``User_Requested_Stop`` in a callback) or a
    RuntimeError; note the signal and raise KeyboardInterrupt after the call whatever it returned."""

    def __enter__(self):
        self.hit = False
        return super().__enter__()

    def noted(self) -> None:
        self.hit = True

    def take(self) -> bool:
        return self.hit


_noted = {"interrupt": False}


class note_interrupts(_NotingSigint):  # noqa: N801 (used like a function: ``with note_interrupts():``)
    """For the whole of a command (the CLI's ``main``): remember every Ctrl-C, so that one swallowed on the way
    (CasADi catches exceptions in some of its C++ paths) still ends the command: :func:`phase` and the commit
    of an :class:`OutputFolder` raise KeyboardInterrupt once a Ctrl-C was noted, and so does the end of the
    block."""

    def __enter__(self):
        _noted["interrupt"] = False
        return super().__enter__()

    def noted(self) -> None:
        _noted["interrupt"] = True

    def take(self) -> bool:
        hit, _noted["interrupt"] = _noted["interrupt"], False
        return hit


def check_interrupted() -> None:
    """Raise KeyboardInterrupt if a Ctrl-C was noted (and perhaps swallowed) since the command started."""
    if _noted["interrupt"]:
        raise KeyboardInterrupt


def phase(label: str, show: bool = True) -> None:
    """One progress line on stderr (flushed, also when piped): what a command is doing now. Also the place where a
    Ctrl-C that was swallowed on the way ends the command (:func:`check_interrupted`)."""
    check_interrupted()
    if show:
        print(label, file=sys.stderr, flush=True)
