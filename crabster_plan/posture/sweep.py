"""The vocabulary of a posture sweep, shared by the three studies (``kind: postures``, ``leg_postures``, ``stance``).

A sweep moves one or two coordinates (:class:`Axis`) of a base point over a regular grid and evaluates a quantity
at every point, for each of its cases (the conditions a point is evaluated in: joint-velocity cases for a leg,
a current for a stance). :class:`Sweep` is the description read from a problem file, :class:`SweepResult` what
evaluating it gave. The physics each study evaluates stays in that study; nothing here knows a model.

=============  ===============================================================================================
symbol         meaning
=============  ===============================================================================================
``base``       the point the axes move away from, SI: a posture [rad] for a leg; a stance's parameters
``values``     an axis' grid in the problem file's unit (degrees for a joint); ``grid = values * scale`` is SI
``value``      the swept quantity on the grid: ``(*shape)``, or ``(cases, joints, *shape)`` for per-joint torques
=============  ===============================================================================================
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from crabster_plan.io.schema import Node, _suggest
from crabster_plan.model.constants import DEG

NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]*$")  # the names of cases and sweeps (they name output files)


def _is_multiple(x: float, period: float) -> bool:
    r = x / period
    return r >= 1 - 1e-9 and abs(r - round(r)) < 1e-9


@dataclass(frozen=True)
class Axis:
    """One swept coordinate ``name`` (a joint, or a stance parameter) from ``start`` to ``stop`` inclusive in steps
    of ``step``, in the problem file's unit; ``scale`` converts that unit to SI (``DEG`` for a joint's degrees);
    ``index`` is the coordinate's position in the base point."""

    name: str
    start: float
    stop: float
    step: float
    index: int
    scale: float = 1.0

    @property
    def count(self) -> int:
        return round((self.stop - self.start) / self.step) + 1

    @property
    def values(self) -> np.ndarray:
        """The grid in the file's unit (e.g. degrees)."""
        return self.start + self.step * np.arange(self.count)

    @property
    def grid(self) -> np.ndarray:
        """The grid in SI units (e.g. radians)."""
        return self.values * self.scale

    @property
    def wrap(self) -> str:
        """For an angle in degrees: ``"closed"`` when the last value repeats the first posture (0..360),
        ``"open"`` when the grid covers whole turns without repeating (-180..179), ``""`` when not periodic."""
        span = self.stop - self.start
        if span > 0 and _is_multiple(span, 360.0):
            return "closed"
        return "open" if _is_multiple(span + self.step, 360.0) else ""


def read_axes(node: Node, names: tuple[str, ...], *, key: str = "joint", suffix: str = "_deg",
              scale: float = DEG, allowed: tuple[str, ...] | None = None) -> tuple[Axis, ...]:
    """The ``axes`` list of a sweep: one or two of ``{<key>, from<suffix>, to<suffix>, step<suffix>}``, each over
    a different one of ``names`` (``allowed``: the names that may be swept, default all), with ``to > from`` and
    a step that divides ``to - from``. The one reader of sweep axes; errors name the key path."""
    axes: list[Axis] = []
    allowed = names if allowed is None else allowed
    lo_key, hi_key, step_key = f"from{suffix}", f"to{suffix}", f"step{suffix}"
    for an in node.children("axes", doc="one axis (a sweep) or two (a map)"):
        name = an.raw(key, form="string", doc=f"the {key} swept")
        if not isinstance(name, str):
            raise an.error(f"expected a name, got {name!r}", key)
        if name not in names:
            raise an.error(f"unknown {key} {name!r}{_suggest(name, names)}; expected one of {', '.join(names)}",
                           key)
        if name not in allowed:
            raise an.error(f"{name} cannot be swept (prismatic joints are not supported yet)", key)
        if any(ax.name == name for ax in axes):
            raise an.error(f"{name} is swept twice", key)
        lo, hi = an.number(lo_key, doc="first grid value"), an.number(hi_key, doc="last grid value")
        step = an.number(step_key, positive=True, doc="grid step (divides the range)")
        if hi <= lo:
            raise an.error(f"expected {hi_key} > {lo_key}, got {hi:g} <= {lo:g}", hi_key)
        ratio = (hi - lo) / step
        if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
            raise an.error(f"expected a step that divides {hi_key} - {lo_key} = {hi - lo:g}, got {step:g}", step_key)
        an.finish()
        axes.append(Axis(name, lo, hi, step, names.index(name), scale))
    if len(axes) > 2:
        raise node.error(f"expected 1 axis (a sweep) or 2 (a map), got {len(axes)}", "axes")
    return tuple(axes)


@dataclass(frozen=True)
class VelocityCase:
    """A joint-velocity vector ``qd`` [rad/s] (one entry per joint) with a name and a label for figures."""

    name: str
    label: str
    qd: tuple[float, ...]


def joint_ref(node: Node, key: str | int, name: object, joints: tuple[str, ...]) -> int:
    """The index of joint ``name`` among ``joints``; an error naming ``key`` and the near miss otherwise."""
    if not isinstance(name, str):
        raise node.error(f"expected a joint name, got {name!r}", key)
    if name not in joints:
        raise node.error(f"unknown joint {name!r}{_suggest(name, joints)}; the leg's joints are "
                         f"{', '.join(joints)}", key)
    return joints.index(name)


def read_velocity_case(vn: Node, leg, taken: list[str]) -> VelocityCase:
    """One entry of a ``velocities`` list, ``{name, label, qd_rad_s: {joint: value}}`` (the joints not named
    0): the one reader of velocity cases. The name (letters, digits, '_' or '-') must not be in ``taken`` (it is
    appended); revolute joints only; at least one non-zero velocity."""
    joints = leg.joint_names
    name = vn.string("name", doc="the case's name (letters, digits, _ or -; unique)")
    if not NAME.match(name):
        raise vn.error("expected letters, digits, '_' or '-'", "name")
    if name in taken:
        raise vn.error(f"velocity names must be unique, {name!r} appears twice", "name")
    label = vn.string("label", name, default_doc="the name", doc="label in figures")
    qn = vn.child("qd_rad_s", doc="joint velocities by joint name (joints not named: 0)")
    qd = [0.0] * len(joints)
    for jname in list(qn.data):
        i = joint_ref(qn, str(jname), jname, joints)
        if leg.joints[i].type != "revolute":
            raise qn.error("prismatic joints are not supported by posture sweeps yet", str(jname))
        qd[i] = qn.number(jname, name="<joint name>", unit="rad/s", doc="the joint's velocity")
    qn.finish()
    if not any(qd):
        raise vn.error("expected at least one non-zero joint velocity", "qd_rad_s")
    vn.finish()
    taken.append(name)
    return VelocityCase(name, label, tuple(qd))


@dataclass(frozen=True)
class Sweep:
    """A grid of points: ``axes`` (1 or 2) moved away from ``base`` (SI; the swept entries are placeholders the
    grid overwrites), ``quantity`` evaluated at every point in each of ``cases`` (the study's conditions:
    :class:`VelocityCase` for a leg, ``(speed [m/s], from_deg)`` for a stance). ``flow`` [m/s, body frame]: the
    water a leg's points stand in (None: the problem's). ``title`` names the figure, ``plot`` what a 2-D map's
    figure shows (``kind: postures``), ``save_npz`` writes the raw map, ``timing_repeats`` extra timed calls."""

    name: str
    axes: tuple[Axis, ...]
    base: tuple[float, ...]
    quantity: str
    cases: tuple = ()
    flow: tuple[float, float, float] | None = None
    title: str = ""
    plot: object = None
    save_npz: bool = False
    timing_repeats: int = 0

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(ax.count for ax in self.axes)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(ax.name for ax in self.axes)

    @property
    def grids(self) -> tuple[np.ndarray, ...]:
        return tuple(ax.grid for ax in self.axes)

    @property
    def states(self) -> int:
        """Points times cases: the number of evaluations."""
        return int(np.prod(self.shape)) * max(1, len(self.cases))

    def points(self) -> np.ndarray:
        """Every grid point (len(base) x N) [SI], the first axis slowest."""
        return grid_points(self.base, tuple(ax.index for ax in self.axes), self.grids)


def grid_points(base, index: tuple[int, ...], grids: tuple[np.ndarray, ...]) -> np.ndarray:
    """``base`` repeated for every point of the grid of ``grids`` (the first slowest) with entries ``index``
    replaced by the grid coordinates: (len(base) x N)."""
    mesh = np.meshgrid(*grids, indexing="ij")
    q = np.repeat(np.asarray(base, float).reshape(-1, 1), mesh[0].size, axis=1)
    for i, m in zip(index, mesh, strict=True):
        q[i] = m.ravel()
    return q


@dataclass(eq=False)
class SweepResult:
    """What evaluating a sweep gave. ``names`` and ``grids`` (SI) of the swept coordinates and ``index`` their
    positions in ``base``; ``value`` the quantity on the grid (module table); ``parts`` what it came from, with
    the grid's shape as trailing axes (e.g. ``D`` (n, *shape)); ``seconds`` of compute; ``sweep`` the description
    it came from (None for a library call); ``nominal_value`` the quantity at the study's nominal point.

    Study-specific: ``joints`` labels the per-joint rows of ``value`` or ``parts``; ``features`` (``kind:
    postures``) the features found on the curves, ``quadrature`` the rule used, ``eval_seconds`` the batched model
    call alone and ``warm_eval_seconds`` the fastest repeat; ``unreachable`` (stance) the points that are no stance.
    """

    names: tuple[str, ...]
    grids: tuple[np.ndarray, ...]
    value: np.ndarray
    seconds: float
    parts: dict[str, np.ndarray] = field(default_factory=dict)
    sweep: Sweep | None = None
    base: np.ndarray | None = None
    index: tuple[int, ...] = ()
    nominal_value: float = math.nan
    joints: tuple[str, ...] = ()
    features: tuple = ()
    quadrature: object = None
    eval_seconds: float = math.nan
    warm_eval_seconds: float | None = None
    unreachable: int = 0

    def postures(self) -> np.ndarray:
        """All grid points (len(base) x N), in the order of ``value.ravel()``."""
        return grid_points(self.base, self.index, self.grids)

    def best(self, k: int = 1) -> np.ndarray:
        """The ``k`` grid points (len(base) x k) with the least value, best first."""
        order = np.argsort(self.value.ravel(), kind="stable")[:k]
        return self.postures()[:, order]

    def case(self, name: str) -> int:
        """The index of the sweep's case called ``name``."""
        return [c.name for c in self.sweep.cases].index(name)

    def find(self, velocity: str, joint: str, kind: str) -> list:
        """The features of ``kind`` of joint ``joint`` in case ``velocity``."""
        return [f for f in self.features if f.velocity == velocity and f.joint == joint and f.kind == kind]
