"""Every documented example runs: README's Python block is executed, its YAML blocks are validated by their
kind's reader, and docs/model.md (the model note the docstrings cite as "MODEL.md §n") names code that exists
and every section the code cites."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
MODEL = (ROOT / "docs" / "model.md").read_text()


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README, re.S)


def test_readme_python_runs_as_written():
    """The block runs from the repository's root in a fresh interpreter (its paths are relative to it) and its
    figures are those of the model: the water's torque opposes the hip-yaw motion, the coarse plan verifies."""
    (code,) = _blocks("python")
    assert "radians" in README[README.index("The same chain from Python"):][:300]
    run = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    water = re.search(r"torque of the water \[N m\]: \[([^\]]*)\]", run.stdout)
    joints = re.search(r"joint torques \[N m\]: \[([^\]]*)\]", run.stdout)
    tau_fluid = [float(v) for v in water.group(1).split()]
    tau = [float(v) for v in joints.group(1).split()]
    assert tau_fluid[0] < 0  # qd = +30 deg/s on hip yaw: the water brakes it
    # only the yaw joint turns, at constant speed about the vertical axis: the leg rotates rigidly, so neither
    # its inertia nor gravity has a moment about that axis and the yaw torque is the water's, D = -tau_fluid
    assert tau[0] == pytest.approx(-tau_fluid[0], rel=1e-6)
    assert "Solve_Succeeded" in run.stdout and "verified True" in run.stdout


def test_readme_campaign_yaml_is_a_valid_campaign(tmp_path):
    """README's campaign block, as it stands, in a folder laid out as problems/ (its base is relative)."""
    from crabster_plan.campaign.spec import expand, load_campaign, validate_cases

    (block,) = [b for b in _blocks("yaml") if b.startswith("kind: campaign")]
    (tmp_path / "campaigns").mkdir()
    (tmp_path / "stroke_rear_leg.yaml").symlink_to(ROOT / "problems" / "stroke_rear_leg.yaml")
    (tmp_path / "robots").symlink_to(ROOT / "problems" / "robots")
    path = tmp_path / "campaigns" / "readme.yaml"
    path.write_text(block)
    c = load_campaign(path)
    cases = expand(c)
    assert len(cases) == 9  # the 3 x 3 grid
    validate_cases(c, cases)
    assert yaml.safe_load(block)["summary"]["pareto"] == ["mean_thrust_N", "peak_torque_ratio"]


def test_docs_model_names_existing_code_and_the_paper():
    paths = set(re.findall(r"`((?:crabster_plan|problems|tests)/[\w/.]+)`", MODEL))
    assert len(paths) >= 12
    missing = [p for p in sorted(paths) if not (ROOT / p).exists()]
    assert not missing, f"docs/model.md names files that do not exist: {missing}"
    assert "International Journal of Ocean System Engineering" in MODEL and "seed/" not in MODEL


def test_every_section_the_code_cites_is_in_docs_model():
    cited = set()
    for path in (ROOT / "crabster_plan").rglob("*.py"):
        cited |= {int(n) for n in re.findall(r"MODEL\.md §(\d+)", path.read_text())}
    cited |= {int(n) for n in re.findall(r"docs/model\.md §(\d+)", README)}
    sections = {int(n) for n in re.findall(r"^## (\d+)\. ", MODEL, re.M)}
    assert cited and cited <= sections, f"cited sections missing from docs/model.md: {sorted(cited - sections)}"


@pytest.mark.parametrize("target", sorted(set(re.findall(r"\]\(((?:docs|problems|results)/[^)#]+)", README))))
def test_readme_links_resolve(target):
    assert (ROOT / target).exists(), f"README links to {target}, which does not exist"


def test_readme_points_to_the_shipped_model_note():
    assert "MODEL.md" not in README
    assert "[docs/model.md](docs/model.md)" in README and "## Problem files" in README
