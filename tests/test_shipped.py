"""Every shipped problem file, planning, stroke, gait or posture study or campaign (with its every case),
validates through the command line."""

from pathlib import Path

from crabster_plan.cli import main

ROOT = Path(__file__).resolve().parent.parent


def test_every_shipped_problem_validates(capsys):
    files = sorted(str(p) for p in (ROOT / "problems").glob("*.yaml"))
    files += sorted(str(p) for p in (ROOT / "problems" / "postures").glob("*.yaml"))
    files += sorted(str(p) for p in (ROOT / "problems" / "gaits").glob("*.yaml"))
    files += sorted(str(p) for p in (ROOT / "problems" / "campaigns").glob("*.yaml"))
    assert len(files) >= 5
    assert main(["validate", *files]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == len(files)
    assert all(": ok: " in line for line in out)
    assert any("posture study scara_paper" in line for line in out)
    assert any("leg posture benchmark cr6000_rear_leg (rear_left, 4 joints)" in line for line in out)
    assert sum("6 walking legs" in line for line in out) == 4  # the shipped gaits
    # the campaigns' distinct cases: any bearing at zero current speed is one case
    assert any("campaign rear_swing_current: 48 parameter sets" in line and "41 distinct plan cases" in line
               for line in out)
