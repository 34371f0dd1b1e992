"""Helpers the commands share: vectors and CSV files from the command line, output places checked before the work."""

from __future__ import annotations

import csv
import hashlib
import io
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from crabster_plan.io.errors import InputError
from crabster_plan.io.schema import check_integer, read_text
from crabster_plan.model.constants import DEG


def parse_vector(text: str, option: str, n: int | None) -> np.ndarray:
    parts = [p for p in text.replace(" ", "").split(",") if p != ""]
    try:
        vals = np.array([float(p) for p in parts])
    except ValueError:
        raise InputError(None, option, f"expected comma-separated numbers, got {text!r}") from None
    if n is not None and len(vals) != n:
        raise InputError(None, option, f"expected {n} comma-separated numbers, got {len(vals)} ({text!r})")
    if not np.all(np.isfinite(vals)):
        raise InputError(None, option, f"expected finite numbers, got {text!r}")
    return vals


def angle_scale(leg, rad: bool) -> np.ndarray:
    """Per-joint factor from command-line units to SI: degrees for revolute joints unless --rad."""
    return np.array([1.0 if (rad or j.type == "prismatic") else DEG for j in leg.joints])


def csv_rows(path: str, what: str) -> tuple[list[str], list[list[str]], list[int]]:
    """Header, data rows and each data row's line in the file (from 1); lines starting with '#' and blank lines
    are skipped."""

    reader = csv.reader(io.StringIO(read_text(path, what)))
    rows, lines = [], []
    for r in reader:
        if r and not r[0].lstrip().startswith("#"):
            rows.append(r)
            lines.append(reader.line_num)
    if not rows:
        return [], [], []
    return [h.strip() for h in rows[0]], rows[1:], lines[1:]


def csv_numbers(path: str, header: list[str], rows: list[list[str]], cols: list[int], lines: list[int]) -> np.ndarray:
    """The finite numbers in columns ``cols`` (len(rows) x len(cols)); errors name the line and the column."""
    data = np.zeros((len(rows), len(cols)))
    for r, (row, line) in enumerate(zip(rows, lines, strict=True)):
        if len(row) > len(header) and any(cell.strip() for cell in row[len(header):]):
            raise InputError(path, f"line {line}", f"expected {len(header)} values (one per header column), got "
                             f"{len(row)}")
        for c, k in enumerate(cols):
            cell = row[k] if k < len(row) else ""
            try:
                data[r, c] = float(cell)
            except ValueError:
                raise InputError(path, f"line {line}, column {header[k]}", f"expected a number, got {cell!r}") from None
            if not math.isfinite(data[r, c]):
                raise InputError(path, f"line {line}, column {header[k]}", f"expected a finite number, got {cell!r}")
    return data


def read_states(path: str, n: int) -> tuple[np.ndarray, np.ndarray]:
    header, rows, lines = csv_rows(path, "states file")
    if not header:
        raise InputError(path, None, "expected a header row q1..qn, qd1..qdn and at least one state")
    want = [f"q{i}" for i in range(1, n + 1)] + [f"qd{i}" for i in range(1, n + 1)]
    missing = [w for w in want if w not in header]
    if missing:
        raise InputError(path, "header", f"expected columns {', '.join(want)}; missing {', '.join(missing)}")
    if not rows:
        raise InputError(path, None, "expected at least one state row after the header")
    data = csv_numbers(path, header, rows, [header.index(w) for w in want], lines)
    return data[:, :n].T, data[:, n:].T


def check_output_dir(out: str, option: str = "-o") -> Path:
    """Refuse, before any work, an output folder that names an existing file or a place that cannot be written
    (the nearest existing ancestor is tried with a temporary folder, removed at once)."""
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise InputError(None, f"{option} {out}", "expected an output folder, got an existing file")
    _check_writable(p, f"{option} {out}", "folder", lambda d: tempfile.TemporaryDirectory(
        prefix=".crabster-plan-check-", dir=d).cleanup())
    return p


def _check_writable(start: Path, key: str, what: str, probe_in) -> None:
    """The nearest existing ancestor of ``start`` is a folder where ``probe_in(folder)`` can write."""
    probe = start
    while not probe.exists() and not probe.is_symlink() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise InputError(None, key, f"expected an output {what}, but {probe} is a file (cannot make a folder in it)")
    try:
        probe_in(probe)
    except OSError as exc:
        raise InputError(None, key, f"expected a writable output place, cannot write into {probe} "
                         f"({exc.strerror})") from None


def workers_of(args) -> int:
    """``--workers``: processes for independent jobs, default one per core, 1 to 256."""
    workers = (os.cpu_count() or 1) if args.workers is None else args.workers
    if workers < 1 or workers > 256:
        raise InputError(None, "--workers", f"expected a number of processes from 1 to 256, got {workers}")
    return workers


def check_count(value: int, option: str, low: int, high: int, why: str) -> int:
    return check_integer(value, None, option, min=low, max=high, why=why)


def choose_leg(robot, name: str | None):
    """The leg ``--leg`` names (or the robot's only leg); errors name the option, the file and the legs."""
    names = ", ".join(lg.name for lg in robot.legs)
    if name is None and len(robot.legs) > 1:
        raise InputError(robot.file, "legs", f"the robot has several legs ({names}); choose one with --leg")
    if name is not None and name not in [lg.name for lg in robot.legs]:
        raise InputError(None, f"--leg {name}", f"no leg called {name!r} in {robot.file}; expected one of {names}")
    return robot.leg(name)


def solved_intervals(meta: dict) -> int | None:
    """The grid an output folder's record (``stroke.json``, ``gait.json``) says it was solved on: its
    ``solver.intervals``, None where the record has none (its problem's own grid then)."""
    solver = meta.get("solver")
    return solver.get("intervals") if isinstance(solver, dict) else None


def find_problem_file(folder: Path, meta: dict, meta_path: Path, given: str | None) -> str:
    """The problem file of an output folder (``meta``: its ``solution.json`` or ``stroke.json``, read from
    ``meta_path``): ``--problem`` if given, else found from the folder (the path stored
    relative to it, then the stored path relative to the working directory and to the folder's ancestors) and
    refused when its SHA-256 differs from the one the run stored."""

    if given is not None:
        return given
    stored = meta.get("problem_file")
    if not isinstance(stored, str):
        raise InputError(str(meta_path), "problem_file", "expected the problem file's path; give --problem FILE")
    cands = []
    if isinstance(meta.get("problem_file_from_output"), str):
        cands.append(folder / meta["problem_file_from_output"])
    cands.append(Path(stored))
    if not Path(stored).is_absolute():
        cands += [anc / stored for anc in folder.absolute().parents]
    found = next((c for c in cands if c.is_file()), None)
    if found is None:
        raise InputError(str(meta_path), "problem_file", f"the problem file {stored} is not found from the working "
                         f"directory or from {folder}; give --problem FILE")
    want = meta.get("problem_sha256")
    if want and hashlib.sha256(found.read_bytes()).hexdigest() != want:
        raise InputError(str(found), None, f"changed since it was solved into {folder} (SHA-256 differs from "
                         f"{meta_path.name}); redraw with --problem FILE to use it as it is now")
    return str(found)


def check_output_file(out: str, option: str = "-o") -> Path:
    """Refuse, before any work, an output file that names an existing folder or a place that cannot be written
    (the nearest existing ancestor is tried with a temporary file, removed at once)."""
    p = Path(out)
    if p.is_dir():
        raise InputError(None, f"{option} {out}", "expected an output file, got an existing folder")
    _check_writable(p.parent, f"{option} {out}", "file", lambda d: tempfile.TemporaryFile(
        prefix=".crabster-plan-check-", dir=d).close())
    return p
