"""Exceptions that the command line turns into one clear line and a non-zero exit."""

from __future__ import annotations


class CrabsterError(Exception):
    """Base class of every error crabster_plan reports to a user without a traceback."""

    exit_code = 2


class InputError(CrabsterError):
    """Bad input: names the file, the key path inside it and what was expected.

    ``str(err)`` is the single line the CLI prints, e.g.
    ``problems/robots/leg.yaml: legs[0].joints[2].dh.a_m: expected a finite number >= 0, got -0.3``.
    """

    def __init__(self, file: str | None, key: str | None, expected: str) -> None:
        self.file = file
        self.key = key
        self.expected = expected
        where = ": ".join(p for p in (file, key) if p)
        super().__init__(f"{where}: {expected}" if where else expected)


class SolveError(CrabsterError):
    """The solver did not converge; carries IPOPT's status, the binding constraints (in the message) and the
    last iterate as a solution object of the problem kind (or None)."""

    exit_code = 3

    def __init__(self, message: str, status: str, solution: object | None = None) -> None:
        super().__init__(message)
        self.status = status
        self.solution = solution


class VerificationError(CrabsterError):
    """A trajectory (plan, retimed path, stroke) fails verification against the exact model; it was exported
    only under an UNVERIFIED name."""

    exit_code = 3


class RetimeError(CrabsterError):
    """The path cannot be time-parameterized (names the joint and the path position where possible)."""

    exit_code = 3


class SimulationError(CrabsterError):
    """A forward simulation failed (the integrator stopped)."""

    exit_code = 3
