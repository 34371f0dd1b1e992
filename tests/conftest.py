"""Shared fixtures for the physics tests of the hydrodynamic-torque model (MODEL.md §1-5).

- ``robot_from_dict``: write a robot description (a plain dict in the YAML schema of ``problems/robots``) to
  a temporary file and load it with :func:`crabster_plan.model.robot_file.load_robot`, so special geometries go
  through the same parser as the shipped robots.
- ``model_cache``: one :class:`~crabster_plan.LegModel` per (robot file, leg, quadrature) for the whole
  session, so each CasADi function is built and compiled once even when several test modules use it.

Compiled functions go to the package's default disk cache (``CRABSTER_PLAN_CACHE`` if set), which makes
repeated runs fast; the cache key hashes the function graph, so a changed model is never served stale.
"""

from __future__ import annotations

import os
import signal
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml

# A test run started in the background of a shell without job control (`cmd &` in a script) inherits SIGINT
# ignored (POSIX), and Python then keeps ignoring it: the run discipline's Ctrl-C tests would test nothing and
# fail. Restore Python's handler, so that the tests and the commands they start (a handled signal is reset to the
# default at exec) see Ctrl-C as a user's terminal delivers it.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

ROOT = Path(__file__).resolve().parent.parent
# An editable install made before crabster_plan/__init__.py existed maps the package as a namespace; with the
# repository root first on sys.path the real package is imported either way.
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
# No background -O1 rebuilds of the NLP libraries during tests: they would compete with the tests for the
# two cores and outlive the run.
os.environ.setdefault("CRABSTER_PLAN_NO_UPGRADE", "1")

from crabster_plan import RECOMMENDED, LegModel, Quadrature, load_robot  # noqa: E402
from crabster_plan.model.robot import Robot  # noqa: E402

ROBOTS = ROOT / "problems" / "robots"
ROBOT_FILES = ("scara_paper.yaml", "cr6000_rear_leg.yaml", "cr6000_forward_leg.yaml", "cr6000.yaml")


def circle_segment(start, end, diameter: float = 1.0, C: float = 1.0) -> dict:
    """A circular segment with a constant drag coefficient, as a YAML dict."""
    return {"from_m": list(map(float, start)), "to_m": list(map(float, end)),
            "section": {"shape": "circle", "diameter_m": float(diameter)},
            "drag": {"model": "constant", "C": float(C)}}


def joint(name: str, theta_deg=0.0, d=0.0, a=0.0, alpha_deg=0.0, segments=(), jtype="revolute") -> dict:
    """One DH row and its link, as a YAML dict."""
    return {"name": name, "type": jtype,
            "dh": {"theta_deg": float(theta_deg), "d_m": float(d), "a_m": float(a),
                   "alpha_deg": float(alpha_deg)},
            "link": {"segments": list(segments)}}


def robot_dict(joints, name="test_robot", rho=1.0, base_xyz=(0, 0, 0), base_rpy_deg=(0, 0, 0)) -> dict:
    return {"name": name, "fluid": {"density_kg_m3": float(rho), "current_m_s": [0.0, 0.0, 0.0]},
            "legs": [{"name": "leg", "base": {"xyz_m": list(map(float, base_xyz)),
                                              "rpy_deg": list(map(float, base_rpy_deg))},
                      "joints": list(joints)}]}


@pytest.fixture(scope="session")
def build(tmp_path_factory):
    """Helpers for special geometries: ``build.circle``, ``build.joint``, ``build.robot`` make YAML dicts and
    ``build.load(spec) -> Robot`` writes one to a temporary file and loads it with ``load_robot``."""
    folder = tmp_path_factory.mktemp("robots")
    counter = [0]

    def load(spec: dict) -> Robot:
        counter[0] += 1
        path = folder / f"robot_{counter[0]}.yaml"
        path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
        return load_robot(path)

    return SimpleNamespace(circle=circle_segment, joint=joint, robot=robot_dict, load=load)


@pytest.fixture
def virtual_machine(monkeypatch):
    """This test in CasADi's virtual machine (``CRABSTER_PLAN_NO_COMPILE=1``): for one-off solves whose NLP no other
    test compiles, where gcc on a cold cache costs many times the evaluation. The numbers are the same bits as
    compiled code (tests/test_repeatability.py checks that)."""
    monkeypatch.setenv("CRABSTER_PLAN_NO_COMPILE", "1")


@pytest.fixture(scope="session")
def shipped_robots() -> dict[str, Robot]:
    return {f: load_robot(ROBOTS / f) for f in ROBOT_FILES}


@pytest.fixture(scope="session")
def model_cache(shipped_robots):
    """``model_cache(file, leg=None, quadrature=RECOMMENDED) -> LegModel`` for the shipped robots."""
    cache: dict[tuple, LegModel] = {}

    def get(file: str, leg: str | None = None, quadrature: Quadrature = RECOMMENDED) -> LegModel:
        key = (file, leg, quadrature)
        if key not in cache:
            cache[key] = LegModel(shipped_robots[file], leg, quadrature)
        return cache[key]

    return get


def _all_legs() -> list[tuple[str, str]]:
    """(robot file, leg name) of every leg of every shipped robot."""
    return [(f, leg.name) for f in ROBOT_FILES for leg in load_robot(ROBOTS / f).legs]


def pytest_generate_tests(metafunc):
    """A test asking for ``shipped_leg`` runs once per leg of every shipped robot file."""
    if "shipped_leg" in metafunc.fixturenames:
        legs = _all_legs()
        metafunc.parametrize("shipped_leg", legs, ids=[f"{f.removesuffix('.yaml')}:{n}" for f, n in legs])


# Longest first. pytest-xdist (``--dist loadscope``) hands each worker the next module in collection order, so
# with the slowest modules at the end one worker is left finishing them alone; in this order (longest
# processing time first, measured from an empty compile cache) the short modules fill in at the end.
SLOW_FIRST = ("test_repeatability.py", "stroke/test_stroke.py", "plan/test_planner.py", "bench/test_bench.py",
              "test_run_discipline.py", "posture/test_posture_search.py", "posture/test_stance_problem.py",
              "test_hostile_inputs.py", "model/test_hydrodynamics.py", "motion/test_simulate.py",
              "model/test_dynamics.py", "posture/test_stance.py", "model/test_added_mass_flow.py",
              "posture/test_postures.py", "motion/test_retime_cli.py", "model/test_environment.py",
              "posture/test_leg_postures.py", "motion/test_retime.py", "test_cli_torque.py",
              "model/test_current_profile.py", "model/test_mjcf.py", "ocp/test_collocation.py")


def pytest_collection_modifyitems(config, items):
    rank = {name: i for i, name in enumerate(SLOW_FIRST)}

    def key(item) -> int:
        rel = Path(str(item.fspath)).resolve().relative_to(ROOT / "tests").as_posix()
        return rank.get(rel, len(rank))

    items.sort(key=key)  # stable: the other modules keep their order, after these
