"""A gait's cycle through the exact model: joint torques, the body's balance, foot forces, margins
(:class:`~crabster_plan.gait.evaluation.GaitEvaluation`), for the optimised gait and the baseline alike.

The exact model is the NLP's own part functions (:func:`~crabster_plan.gait.transcription.leg_part_function`,
:func:`~crabster_plan.gait.transcription.body_part_function`) built with the recommended strip quadrature and
evaluated with the exact speed (``eps = 0``) in physical units: one model, two quadratures.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from crabster_plan.gait.evaluation import GaitEvaluation
from crabster_plan.gait.problem import GaitProblem
from crabster_plan.gait.transcription import (
    BODY_PAR,
    LEG_BODY_INDEX,
    LEG_PAR,
    NA,
    NB,
    LegRows,
    body_aux,
    body_part_function,
    leg_part_function,
    weight_in_water,
)
from crabster_plan.model.actuators import envelope_ratio
from crabster_plan.model.hydrodynamics import RECOMMENDED
from crabster_plan.model.robot import rpy_matrix
from crabster_plan.model.support import convex_hull, polygon_margin
from crabster_plan.ocp.nlp import ParameterSlots


class ExactGait:
    """The exact model of a gait problem's robot: one leg part per leg file and the body part, unscaled."""

    def __init__(self, problem: GaitProblem) -> None:
        self.problem = p = problem
        self._fns: dict[tuple, tuple[ca.Function, LegRows]] = {}
        self.leg_fn: dict[str, tuple[ca.Function, LegRows]] = {}
        for leg in p.legs:
            if leg.joints not in self._fns:
                ones = np.ones(leg.dof)
                self._fns[leg.joints] = leg_part_function(
                    p.robot, leg, RECOMMENDED, p.body_clearance,
                    {"q_s": ones, "v_s": ones, "a_s": ones, "tau_ref": ones}, exact=True,
                    profile=p.environment.profile)
            self.leg_fn[leg.name] = self._fns[leg.joints]
        self.body_fn = body_part_function(p.robot, len(p.legs), [], p.environment.profile)
        base = {"current": p.environment.current_world, "gravity": (0.0, 0.0, -p.environment.g), "eps": 0.0,
                "mu": p.friction, "band": p.near_bed_band or 1.0, "vmax": p.near_bed_speed or 1.0, "f_s": 1.0,
                "W_s": 1.0, "pose_s": np.ones(NB), "aux_s": np.ones(NA), "w_cot": 0.0, "w_drag": 0.0, "w_friction": 0.0,
                "w_effort": 0.0, "d_min": 1.0}
        slots = ParameterSlots(LEG_PAR)
        self.leg_par = {leg.name: slots.pack({**base, "R": np.array(leg.base_rotation).ravel(order="F"),
                                              "p": np.array(leg.base_xyz)}) for leg in p.legs}
        self.body_par = ParameterSlots(BODY_PAR).pack(base)
        self.weight = weight_in_water(p.robot)
        self._dist: dict[int, ca.Function] = {}

    def legs_at(self, body: np.ndarray, q: dict, qd: dict, qdd: dict, forces: np.ndarray) -> dict:
        """Per leg name, the leg part's outputs at K samples: ``tau`` (n, K) [N m], ``foot`` (3, K) [m, world],
        ``wrench`` (6, K) [N, N m; body frame], ``heights`` (m, K), ``gaps``, ``P_el``, ``P_water`` (K,) [W]."""
        K = body.shape[1]
        out = {}
        bb = np.vstack([body, body_aux(self.problem, body)])[list(LEG_BODY_INDEX)]
        for i, leg in enumerate(self.problem.legs):
            fn, rows = self.leg_fn[leg.name]
            w = np.vstack([bb, q[leg.name], qd[leg.name], qdd[leg.name], forces[:, i, :], np.zeros((9, K))])
            y, _l, c = (np.asarray(v) for v in fn.map(K)(w, ca.repmat(ca.DM(self.leg_par[leg.name]), 1, K)))
            sl = rows.slices()
            out[leg.name] = {k: y[sl[k]] for k in ("foot", "wrench", "heights", "gaps")}
            out[leg.name]["tau"] = y[sl["tau"]]
            out[leg.name]["P_el"], out[leg.name]["P_water"] = c[0], c[1]
        return out

    def body_at(self, body: np.ndarray, legs: dict) -> tuple[np.ndarray, np.ndarray]:
        """The body's Newton-Euler residual (6, K) [N, N m; body frame, about its origin] with the legs' wrenches
        ``legs`` (of :meth:`legs_at`), and the power the water takes from the body (K,) [W]."""
        K = body.shape[1]
        blocks = [body, body_aux(self.problem, body)]
        for leg in self.problem.legs:
            blocks += [np.zeros((3, K)), legs[leg.name]["wrench"]]
        y, _l, c = (np.asarray(v) for v in self.body_fn.map(K)(np.vstack(blocks),
                                                                 ca.repmat(ca.DM(self.body_par), 1, K)))
        return y[0:6], c[0]

    def balance_forces(self, body: np.ndarray, q: dict, qd: dict, qdd: dict, stance: np.ndarray,
                       near: np.ndarray | None = None) -> np.ndarray:
        """Foot forces (3, L, K) [N, world] that balance the body at every sample, least squares: the smallest
        ``sum |f_l - near_l|^2`` over the stance feet with the body's residual zero (the residual is affine in the
        forces: ``r(f) = r(0) + A f``, ``A`` from the feet's places and the body's attitude). ``near`` None (zero):
        the textbook distribution; the collocation's forces interpolated: their least correction that balances the
        body between the points, where the motion is the interpolant's."""
        L, K = len(self.problem.legs), body.shape[1]
        zero = np.zeros((3, L, K))
        near = zero if near is None else np.where(stance[None], near, 0.0)
        legs0 = self.legs_at(body, q, qd, qdd, zero)
        r0, _ = self.body_at(body, legs0)
        f = near.copy()
        for k in range(K):
            R = _rotation(body[3:6, k])
            cols, idx = [], []
            for i, leg in enumerate(self.problem.legs):
                if not stance[i, k]:
                    continue
                p_b = R.T @ (legs0[leg.name]["foot"][:, k] - body[0:3, k])
                A = np.vstack([R.T, _skew(p_b) @ R.T])  # body-frame force and moment of a world foot force
                cols.append(A)
                idx.append(i)
            if not idx:  # no foot in contact: the body rides on its dynamics
                continue
            A = np.hstack(cols)
            f0 = np.concatenate([near[:, i, k] for i in idx])
            sol = f0 + np.linalg.lstsq(A, -r0[:, k] - A @ f0, rcond=None)[0]
            for j, i in enumerate(idx):
                f[:, i, k] = sol[3 * j:3 * j + 3]
        return f

    def admissible_forces(self, body: np.ndarray, q: dict, qd: dict, qdd: dict, stance: np.ndarray,
                          near: np.ndarray, floor: np.ndarray) -> np.ndarray:
        """Foot forces (3, L, K) [N, world] nearest to ``near`` (least squares) that balance the body at every
        sample AND are admissible: inside the friction cones ``f_x^2 + f_y^2 <= mu^2 f_z^2`` with ``f_z >= floor
        f_min`` (``floor`` (L, K): :func:`~crabster_plan.gait.schedule.normal_force_floor`; a small IPOPT problem per
        sample). Where no such forces exist the least-squares balance
        (:meth:`balance_forces`) is returned for that sample, so that the verification reports what breaks."""
        p = self.problem
        L, K = len(p.legs), body.shape[1]
        stance = stance & (floor > 0)  # a foot at its touchdown or lift-off instant carries nothing
        ls = self.balance_forces(body, q, qd, qdd, stance, near=near)
        zero = np.zeros((3, L, K))
        legs0 = self.legs_at(body, q, qd, qdd, zero)
        r0, _ = self.body_at(body, legs0)
        out = ls.copy()
        for k in range(K):
            idx = [i for i in range(L) if stance[i, k]]
            if not idx:
                continue
            f_ls = np.concatenate([ls[:, i, k] for i in idx])
            fmin = np.array([floor[i, k] * p.min_normal_force for i in idx])
            if _admissible(f_ls, p.friction, fmin):
                continue
            R = _rotation(body[3:6, k])
            A = np.hstack([np.vstack([R.T, _skew(R.T @ (legs0[p.legs[i].name]["foot"][:, k] - body[0:3, k])) @ R.T])
                           for i in idx])
            f0 = np.concatenate([near[:, i, k] for i in idx])
            solver = self._distributor(len(idx))
            sc = max(abs(self.weight) / len(idx), 1.0)
            par = np.concatenate([A.ravel(order="F"), -r0[:, k] / sc, f0 / sc, [p.friction, 0.0]])
            lbx = np.ravel([[-np.inf, -np.inf, v / sc] for v in fmin])
            res = solver(x0=np.maximum(f_ls, 0) / sc, p=par, lbx=lbx, ubx=np.inf,
                         lbg=np.concatenate([np.zeros(6), np.full(len(idx), -np.inf)]), ubg=np.zeros(6 + len(idx)))
            f = np.asarray(res["x"]).ravel() * sc
            if solver.stats()["success"] and np.abs(A @ f + r0[:, k]).max() <= 1e-6 * max(abs(self.weight), 1.0):
                for j, i in enumerate(idx):
                    out[:, i, k] = f[3 * j:3 * j + 3]
        return out

    def _distributor(self, m: int) -> ca.Function:
        """``min |f - f0|^2`` s.t. ``A f = b``, the friction cones and ``f_z >= f_min`` for ``m`` stance feet
        (scaled forces)."""
        if m not in self._dist:
            f = ca.SX.sym("f", 3 * m)
            par = ca.SX.sym("par", 18 * m + 6 + 3 * m + 2)
            A = ca.reshape(par[:18 * m], 6, 3 * m)
            b, f0, mu = par[18 * m:18 * m + 6], par[18 * m + 6:21 * m + 6], par[21 * m + 6]
            g = [ca.mtimes(A, f) - b] + [f[3 * i] ** 2 + f[3 * i + 1] ** 2 - mu ** 2 * f[3 * i + 2] ** 2
                                         for i in range(m)]
            self._dist[m] = ca.nlpsol(f"gait_forces_{m}", "ipopt", {"x": f, "p": par, "f": ca.sumsqr(f - f0),
                                                                    "g": ca.vertcat(*g)}, _QUIET)
        return self._dist[m]

    def evaluate(self, t: np.ndarray, body: np.ndarray, q: dict, qd: dict, qdd: dict, forces: np.ndarray,
                 stance: np.ndarray, stride: float) -> GaitEvaluation:
        """The :class:`GaitEvaluation` of one cycle sampled at ``t`` (K,) [s]: ``body`` (18, K) pose, rate,
        acceleration; per leg ``q, qd, qdd`` (n, K); ``forces`` (3, L, K) [N, world]; ``stance`` (L, K)."""
        p = self.problem
        L, K = len(p.legs), t.size
        legs = self.legs_at(body, q, qd, qdd, forces)
        resid, P_body = self.body_at(body, legs)
        feet = np.stack([legs[leg.name]["foot"] for leg in p.legs], axis=1)
        fz = forces[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            usage = np.where(stance & (fz > 0), np.hypot(forces[0], forces[1]) / (p.friction * fz), 0.0)
            # a foot with no normal force slides as soon as it carries any tangential force; unloaded it does not
            usage = np.where(stance & (fz <= 0) & (np.hypot(forces[0], forces[1]) > 0), np.inf, usage)
        # NaN where the feet carry nothing (the force ramps of a tripod's handover: the body rides on its dynamics)
        margin = np.full(K, np.nan)
        for k in range(K):
            on = stance[:, k] & (fz[:, k] > 1e-9 * max(abs(self.weight), 1.0))
            if on.sum() < 3 and on.any():
                pts = feet[0:2, on, k]
                cop = (pts * fz[on, k]).sum(axis=1) / fz[on, k].sum()
                # fewer than three loaded feet: a segment or a point, the centre of pressure on its boundary at best
                margin[k] = -float(np.min(np.linalg.norm(pts - cop[:, None], axis=0))) if on.sum() == 1 else \
                    -_segment_distance(pts[:, 0], pts[:, 1], cop)
            elif on.sum() >= 3:
                pts = feet[0:2, on, k]
                cop = (pts * fz[on, k]).sum(axis=1) / fz[on, k].sum()
                margin[k] = polygon_margin(convex_hull(pts), cop)
        clearance = np.zeros((L, K))
        tau, ratio, env, power = {}, {}, {}, {}
        for i, leg in enumerate(p.legs):
            h = legs[leg.name]["heights"]
            low = h.min(axis=0) if h.size else np.full(K, np.inf)
            clearance[i] = low
            tau[leg.name] = legs[leg.name]["tau"]
            lim = p.torque_bounds[leg.name]
            ratio[leg.name] = np.abs(tau[leg.name]) / np.where(np.isfinite(lim), lim, np.inf)[:, None]
            e = envelope_ratio(leg, tau[leg.name], qd[leg.name])
            env[leg.name] = np.nan_to_num(e, nan=0.0)
            power[leg.name] = legs[leg.name]["P_el"]
        P_el = sum(power.values())
        P_drag = sum(legs[leg.name]["P_water"] for leg in p.legs) + P_body
        T = float(t[-1] - t[0])
        return GaitEvaluation(
            t=t, period=T, stride=stride, direction=p.direction, legs=tuple(p.leg_names), pose=body[0:6],
            pose_rate=body[6:12], pose_acc=body[12:18], q=q, qd=qd, qdd=qdd, tau=tau, torque_ratio=ratio,
            envelope_ratio=env, power=power, feet=feet, forces=forces, stance=stance, friction_usage=usage,
            normal_force=np.where(stance, fz, 0.0), tipover_margin=margin, clearance=clearance,
            foot_height=feet[2], body_residual=resid, electrical_power=P_el, drag_power=P_drag,
            current=np.asarray(p.environment.current_world, float))


_QUIET = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.tol": 1e-10,
          "ipopt.constr_viol_tol": 1e-9, "ipopt.max_iter": 200}


def _admissible(f: np.ndarray, mu: float, f_min: np.ndarray, tol: float = 1e-9) -> bool:
    F = f.reshape(-1, 3)
    return bool(np.all(F[:, 2] >= f_min * (1 - tol)) and np.all(np.hypot(F[:, 0], F[:, 1]) <= mu * F[:, 2] * (1 + tol)))


def _segment_distance(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> float:
    t = np.clip(np.dot(c - a, b - a) / max(np.dot(b - a, b - a), 1e-300), 0.0, 1.0)
    return float(np.linalg.norm(c - (a + t * (b - a))))


def _rotation(rpy) -> np.ndarray:
    return rpy_matrix(*rpy)


def _skew(v) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])

