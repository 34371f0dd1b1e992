"""The figures' reading aids, checked through the figure objects the drawing functions return: limit lines
labelled per joint, panels scaled to the motion, torque jumps found where a step function jumps; and the progress
bar writes plain lines (no carriage returns) when its stream is not a terminal."""

from __future__ import annotations

import io

import numpy as np
import pytest

from crabster_plan.io.figures import limit_panel, plt, torque_jumps
from crabster_plan.io.progress import ProgressBar
from crabster_plan.plan.plots import joints_figure

NAMES = ("hip_yaw", "hip_pitch", "knee", "roll")


def motion(K: int = 201):
    t = np.linspace(0.0, 2.0, K)
    s = np.sin(np.pi * t / 2.0)
    # rates [rad/s]: hip_yaw reaches its 1.0 rad/s limit, the others stay far below theirs
    qd = np.vstack([1.0 * s, 0.2 * s, -0.1 * s, 0.05 * s])
    tau = np.vstack([250 * s, 80 * s, -20 * s, 3 * s])
    q = np.cumsum(qd, axis=1) * (t[1] - t[0])
    env = np.abs(tau) / 300.0
    return {"t": t, "q": q, "qd": qd, "tau": tau, "envelope_ratio": env}


def limit_lines(ax):
    return [ln for ln in ax.get_lines() if ln.get_gid() == "limit"]


def test_joints_limit_lines_are_labelled_per_joint_and_the_rate_panel_fits_the_motion():
    a = motion()
    vel = np.array([1.0, 1.57, 2.0, 7.0])  # [rad/s]
    torque = np.array([300.0, 375.0, 300.0, 52.8])  # [N m]; hip_yaw and knee share one value
    fig = joints_figure(a, NAMES, "test", knot_t=a["t"][::10], limits={"velocity": vel, "torque": torque})
    try:
        axes = fig.axes
        rate, torq = axes[1], axes[2]
        peak_deg = np.degrees(np.max(np.abs(a["qd"])))
        lo, hi = rate.get_ylim()
        assert hi == pytest.approx(1.15 * peak_deg) and lo == pytest.approx(-1.15 * peak_deg)
        # only hip_yaw's rate limit (57.3 deg/s, where it binds) falls inside; it is drawn at +-57.3 and named
        lines = limit_lines(rate)
        assert sorted(round(float(ln.get_ydata()[0]), 6) for ln in lines) == [round(-np.degrees(1.0), 6),
                                                                              round(np.degrees(1.0), 6)]
        assert all(ln.get_label() == "limit hip_yaw" for ln in lines)
        texts = [t.get_text() for t in rate.texts if t.get_gid() == "limit"]
        assert texts == [f"hip_yaw ±{np.degrees(1.0):.3g} binds"]
        note = next(t for t in (rate.title, rate._left_title) if t.get_gid() == "ratios").get_text()
        assert "hip_yaw 1.00" in note and "hip_pitch 0.13" in note and "hip_pitch, knee, roll" in note
        # torque: the axis spans 1.15 x 250 = 287.5 N m, so no limit of 300 or more is drawn; roll's 52.8 is
        tl = limit_lines(torq)
        assert {ln.get_label() for ln in tl} == {"limit roll"}
        assert torq.get_ylim()[1] == pytest.approx(1.15 * 250)
        # the envelope ratio panel: the worst ratio 250 / 300 written, the envelope at 1
        env_note = next(t for t in (axes[3].title, axes[3]._left_title) if t.get_gid() == "ratios").get_text()
        assert "worst 0.83" in env_note
    finally:
        plt.close(fig)


def test_shared_limit_values_share_one_labelled_line():
    t = np.linspace(0, 1, 50)
    v = np.vstack([290 * np.sin(3 * t), 280 * np.cos(3 * t), 10 * t])
    fig, ax = plt.subplots()
    try:
        ratio = limit_panel(ax, t, v, ("hip_yaw", "knee", "roll"), [300.0, 300.0, np.inf], ("C0", "C1", "C2"))
        labels = {ln.get_label() for ln in limit_lines(ax)}
        assert labels == {"limit hip_yaw, knee"}
        assert [t.get_text() for t in ax.texts if t.get_gid() == "limit"] == ["hip_yaw, knee ±300"]
        np.testing.assert_allclose(ratio[:2], [np.max(np.abs(v[0])) / 300, np.max(np.abs(v[1])) / 300])
        assert np.isnan(ratio[2])
    finally:
        plt.close(fig)


def test_torque_jumps_finds_the_steps_of_a_step_function_and_not_its_slopes():
    t = np.linspace(0.0, 2.0, 401)
    tau = 30 * np.cos(t) + np.where(t < 1.3, 25.0, -25.0)  # one jump of -50 N m between 1.295 and 1.3 s
    jumps = torque_jumps(t, tau, limit=300.0)
    assert len(jumps) == 1
    tj, step = jumps[0]
    k = int(np.searchsorted(t, 1.3))
    assert tj == pytest.approx(0.5 * (t[k - 1] + t[k])) and step == pytest.approx(tau[k] - tau[k - 1])
    assert torque_jumps(t, 30 * np.cos(t), limit=300.0) == []


class _Pipe(io.StringIO):
    def isatty(self) -> bool:
        return False


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_writes_one_plain_line_per_job_when_piped():
    out = _Pipe()
    with ProgressBar(3, "postures", "job", True, stream=out) as bar:
        for what in ("search 0", "map 1", "current 2"):
            bar.update(what)
    text = out.getvalue()
    assert "\r" not in text
    lines = text.splitlines()
    assert [ln.split("  ")[0] for ln in lines] == ["postures: [1/3] search 0", "postures: [2/3] map 1",
                                                    "postures: [3/3] current 2"]


def test_progress_is_a_tqdm_bar_on_a_terminal_and_silent_when_off():
    term = _Terminal()
    with ProgressBar(2, "postures", "job", True, stream=term) as bar:
        bar.update("a")
        bar.update("b")
    assert "\r" in term.getvalue() and "2/2" in term.getvalue()
    quiet = _Pipe()
    with ProgressBar(2, "postures", "job", False, stream=quiet) as bar:
        bar.update("a")
    assert quiet.getvalue() == ""
