"""IPOPT as the collocation NLPs use it: one option set, a live progress line, and the thread count of the
per-point derivative maps."""

from __future__ import annotations

import os
import sys

import casadi as ca

THREADS = min(2, os.cpu_count() or 1)  # per-point derivative maps run on both cores


def ipopt_options(user: dict, label: str, nx: int, ng: int, verbose: bool, progress: bool
                  ) -> tuple[dict, ca.Callback | None]:
    """IPOPT options of the collocation NLPs (tolerance 1e-8, adaptive barrier, the problem file's options on
    top) and, for a quiet run with progress, the live-line iteration callback (keep it alive while solving)."""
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

    def __init__(self, nx: int, ng: int, label: str, stream=sys.stderr) -> None:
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
        # one live line on a terminal; in a log file only every 25th iteration
        if self.stream.isatty():
            self.stream.write(f"\r{self.label}: IPOPT iteration {self.k:4d}, objective {float(arg[1]):.6g}   ")
        elif self.k % 25 == 0:
            self.stream.write(f"{self.label}: IPOPT iteration {self.k:4d}, objective {float(arg[1]):.6g}\n")
        self.stream.flush()
        return [0]
