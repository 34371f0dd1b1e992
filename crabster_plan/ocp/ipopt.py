"""IPOPT as the collocation NLPs use it: one option set, a live progress line, and the thread count of the
per-point derivative maps."""

from __future__ import annotations

import functools
import io
import math
import os
import re
import sys
import tempfile
from collections.abc import Mapping
from typing import Any

import casadi as ca

from crabster_plan.io.errors import InputError
from crabster_plan.io.schema import _describe, _suggest


@functools.cache
def single_thread_blas() -> bool:
    """Run the OpenBLAS bundled with CasADi (MUMPS's BLAS) on one thread, unless ``OPENBLAS_NUM_THREADS`` says
    otherwise; whether it was set. MUMPS factorises the KKT systems of these NLPs in small dense fronts, where
    BLAS threads gain nothing on two cores and spin against the NLP's own derivative threads and any other work:
    the four-leg stroke's solve took 11.3-19.6 s here with the default threads (1.8-7.4 s of it in the kernel),
    11.2-14.7 s (1.2-1.3 s) on one; the same iterates to the last bit (the BLAS splits its work by output blocks,
    not along sums). Only that library is set: numpy's BLAS and the environment of child processes are left as
    they are."""
    if "OPENBLAS_NUM_THREADS" in os.environ:
        return False
    import ctypes
    from pathlib import Path

    lib = Path(ca.__file__).resolve().parent / "libcasadi-tp-openblas.so.0"
    if not lib.exists():  # another CasADi build (conda, source): its BLAS is its own business
        return False
    try:
        ctypes.CDLL(str(lib)).openblas_set_num_threads(1)
    except (OSError, AttributeError):
        return False
    return True


def ipopt_options(user: dict, label: str, nx: int, ng: int, verbose: bool, progress: bool
                  ) -> tuple[dict, ca.Callback | None]:
    """IPOPT options of the collocation NLPs (tolerance 1e-8, adaptive barrier, the problem file's options on
    top) and, for a quiet run with progress, the live-line iteration callback (keep it alive while solving).
    Sets MUMPS's BLAS to one thread (:func:`single_thread_blas`)."""
    single_thread_blas()
    opts = {"print_time": False, "ipopt.print_level": 5 if verbose else 0, "ipopt.sb": "yes",
            "ipopt.tol": 1e-8, "ipopt.max_iter": 1000, "ipopt.mu_strategy": "adaptive"}
    for k, v in user.items():
        opts[f"ipopt.{k}"] = v
    cb = None
    if progress and not verbose:
        cb = _Progress(nx, ng, label)
        opts["iteration_callback"] = cb
    return opts, cb


class _Progress(ca.Callback):
    """IPOPT iterations summarised on one live line (stderr)."""

    def __init__(self, nx: int, ng: int, label: str, stream=None) -> None:
        # None: the sys.stderr of the moment of each write (not the one this module was imported under, which a
        # caller may have replaced and closed since)
        ca.Callback.__init__(self)
        self.nx, self.ng, self.label, self.stream, self.k = nx, ng, label, stream, 0
        self.construct("progress", {"enable_fd": False})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        name = ca.nlpsol_out(i)
        if name in ("f",):
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        self.k += 1
        stream = self.stream or sys.stderr
        # one live line on a terminal; in a log file only every 25th iteration
        if stream.isatty():
            stream.write(f"\r{self.label}: IPOPT iteration {self.k:4d}, objective {float(arg[1]):.6g}   ")
        elif self.k % 25 == 0:
            stream.write(f"{self.label}: IPOPT iteration {self.k:4d}, objective {float(arg[1]):.6g}\n")
        stream.flush()
        return [0]


# ---- the problem files' `solver.ipopt` options, checked against IPOPT's own catalogue ---------------------------
@functools.lru_cache(maxsize=1)
def ipopt_catalogue() -> dict[str, dict] | None:
    """IPOPT's own option list, from the IPOPT that CasADi loads: name -> {"type": "real" | "integer" | "string",
    "values": allowed strings or None, "range": (low, low_strict, high, high_strict) or None}. None when IPOPT
    cannot be asked (the options are then checked by :func:`check_ipopt_options` through IPOPT itself only)."""
    text = _ipopt_output({"print_level": 5, "print_options_documentation": "yes", "print_advanced_options": "yes",
                          "print_options_mode": "doxygen"})[1]
    blocks = re.split(r"^\\anchor OPT_", text, flags=re.M)[1:]
    out: dict[str, dict] = {}
    for b in blocks:
        name = b.split(None, 1)[0]
        kind = re.search(r"this (real|integer|string) option", b)
        if not kind:
            continue
        entry: dict[str, Any] = {"type": kind.group(1), "values": None, "range": None}
        if entry["type"] == "string" and "Possible values:" in b:
            rest = b.split("Possible values:", 1)[1].split("</blockquote>", 1)[0]
            first = rest.splitlines()[0].strip()
            values = [v.strip() for v in first.split(",")] if first else re.findall(r"^ - ([^:\s]+):", rest, re.M)
            entry["values"] = None if "*" in values else values
        rng = re.search(r"valid range for this \w+ option is (.*?) and its default", b, re.S)
        if rng and rng.group(1).strip() != "unrestricted":
            entry["range"] = _ipopt_range(rng.group(1).replace("&le;", "<="), name)
        out[name] = entry
    return out or None


def _ipopt_range(text: str, name: str) -> tuple | None:
    parts = text.split(name)
    if len(parts) != 2:
        return None
    try:
        lo = hi = None
        lo_strict = hi_strict = False
        left, right = parts[0].strip(), parts[1].strip()
        if left:
            num, op = left.rsplit(" ", 1)
            lo, lo_strict = float(num.replace("+inf", "inf")), op == "<"
        if right:
            op, num = right.split(" ", 1)
            hi, hi_strict = float(num.replace("+inf", "inf")), op == "<"
    except ValueError:
        return None
    return lo, lo_strict, hi, hi_strict


def _ipopt_output(options: dict, solve: bool = False) -> tuple[str | None, str]:
    """Build (and with ``solve`` run) a one-variable IPOPT solver with ``options``: (CasADi's error, or IPOPT's
    status when it is Invalid_Option, or None; what IPOPT printed)."""


    x = ca.SX.sym("x")
    opts = {"print_time": False, "ipopt.sb": "yes", "ipopt.print_level": 0}
    opts.update({f"ipopt.{k}": v for k, v in options.items()})
    err = None
    said = io.StringIO()
    with tempfile.TemporaryFile() as fh:
        sys.stdout.flush()
        saved, saved_stdout = os.dup(1), sys.stdout
        # CasADi sends IPOPT's output to Python's sys.stdout; anything printed from C++ goes to descriptor 1
        os.dup2(fh.fileno(), 1)
        sys.stdout = said
        try:
            solver = ca.nlpsol("ipopt_option_check", "ipopt", {"x": x, "f": x * x}, opts)
            if solve:
                solver(x0=1.0)
                if solver.stats().get("return_status") == "Invalid_Option":
                    err = "Invalid_Option"
        except RuntimeError as exc:
            err = str(exc)
        finally:
            sys.stdout = saved_stdout
            os.dup2(saved, 1)
            os.close(saved)
        fh.seek(0)
        text = said.getvalue() + fh.read().decode("utf-8", "replace")
    return err, text


def check_ipopt_options(options: Any, file: str | None, path: str) -> dict:
    """Validate ``solver.ipopt``: a mapping of IPOPT option names to values, each name in IPOPT's option list
    (near-miss suggestion otherwise), each value of the option's type and in its range or settings; then IPOPT
    itself is given the options, so nothing it would refuse reaches a solve. Returns the options (a YAML
    ``yes``/``no`` read as a boolean turned back into the string IPOPT wants)."""
    if not isinstance(options, Mapping):
        raise InputError(file, path, f"expected a mapping of IPOPT option names to values, got {_describe(options)}")
    cat = ipopt_catalogue()
    out: dict[str, Any] = {}
    for name, value in options.items():
        key = f"{path}.{name}"
        if not isinstance(name, str):
            raise InputError(file, key, "expected an IPOPT option name")
        if cat is not None:
            if name not in cat:
                hint = _suggest(name, cat)
                raise InputError(file, key, f"unknown IPOPT option{hint}; see IPOPT's options reference")
            spec = cat[name]
            if spec["type"] == "string":
                if isinstance(value, bool) and spec["values"] and {"yes", "no"} <= set(spec["values"]):
                    value = "yes" if value else "no"
                if not isinstance(value, str):
                    allowed = f": one of {', '.join(spec['values'])}" if spec["values"] else ""
                    raise InputError(file, key, f"expected a string{allowed}, got {_describe(value)}")
                if spec["values"] and value not in spec["values"]:
                    raise InputError(file, key, f"expected one of {', '.join(spec['values'])}, got {value!r}"
                                     f"{_suggest(value, spec['values'])}")
            else:
                integer = spec["type"] == "integer"
                if isinstance(value, bool) or not isinstance(value, int if integer else int | float):
                    raise InputError(file, key, f"expected {'an integer' if integer else 'a number'}, "
                                     f"got {_describe(value)}")
                if not integer:
                    value = float(value)
                    if math.isnan(value):
                        raise InputError(file, key, "expected a number, got nan")
                if spec["range"] is not None:
                    lo, lo_strict, hi, hi_strict = spec["range"]
                    if ((lo is not None and (value < lo or (lo_strict and value == lo)))
                            or (hi is not None and (value > hi or (hi_strict and value == hi)))):
                        want = " and ".join(w for w in (
                            None if lo is None else f"{'>' if lo_strict else '>='} {lo:g}",
                            None if hi is None else f"{'<' if hi_strict else '<='} {hi:g}") if w)
                        raise InputError(file, key, f"expected {'an integer' if integer else 'a number'} {want}, "
                                         f"got {value:g}")
        elif isinstance(value, bool) or not isinstance(value, str | int | float):
            raise InputError(file, key, f"expected a number or a string, got {_describe(value)}")
        out[name] = value
    # IPOPT itself takes the options on a one-variable problem (a linear solver that is not built in, such as
    # ma27 without the HSL library, shows only when it solves); options that write files are left out
    trial = {k: v for k, v in out.items() if k not in ("output_file", "option_file_name")}
    if trial:
        err, text = _ipopt_output(trial, solve=True)
        if err is not None:
            lines = [ln.strip() for ln in (text + "\n" + err).splitlines() if ln.strip()]
            said = next((ln for ln in lines if "not a valid setting" in ln or "No such IPOPT option" in ln
                         or "error occured" in ln or "error occurred" in ln or "not available" in ln
                         or "Tried to obtain" in ln), "IPOPT refuses these options")
            if err == "Invalid_Option" and "linear_solver" in out and said == "IPOPT refuses these options":
                said = f"IPOPT cannot load the linear solver {out['linear_solver']!r} (not in this build)"
            m = re.search(r"Option: (\w+)|option: (\w+)", said)
            opt = next((g for g in m.groups() if g), None) if m else None
            if opt is None and err == "Invalid_Option" and "linear_solver" in out:
                opt = "linear_solver"
            raise InputError(file, f"{path}.{opt}" if opt else path, said.rstrip("."))
    return out
