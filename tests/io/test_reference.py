"""The problem-file reference (``crabster-plan schema``, ``docs/problem-files.md``) is generated from the readers
that validate the files: these tests make it impossible for the two to drift apart."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from crabster_plan.commands.schema import KINDS, ROOT, example_files, kind_fields, markdown, reference_rows
from crabster_plan.io.errors import InputError
from crabster_plan.io.reference import merge
from crabster_plan.io.schema import ASKED, MAX_INTERVALS, MAX_RADAU_DEGREE, Node, recording

PACKAGE = ROOT / "crabster_plan"
ACCESSORS = {"string", "number", "integer", "boolean", "vector", "child", "children", "raw"}


@pytest.fixture(scope="module")
def recorded():
    """Every kind's reader run over its examples with recording on: kind -> fields."""
    return {kind: kind_fields(kind) for kind in KINDS}


def _accessor_calls() -> list[tuple[str, int, int, str]]:
    """Every Node accessor call in the modules that read problem files: (module, first line, last line, code)."""
    calls = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path == PACKAGE / "io" / "schema.py":
            continue
        src = path.read_text()
        if "from crabster_plan.io.schema import" not in src or "Node" not in src:
            continue
        for n in ast.walk(ast.parse(src)):
            if isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute) and n.func.attr in ACCESSORS:
                calls.append((str(path.relative_to(PACKAGE)), n.lineno, n.end_lineno, ast.unparse(n)[:100]))
    return calls


def test_every_key_a_reader_accepts_has_a_meaning(recorded):
    missing = sorted({(k, f.path, f.site) for k, fs in recorded.items() for f in fs if not f.doc and f.form != ASKED})
    assert not missing, f"accessor calls without doc= (add a short meaning at the call): {missing}"


def test_the_examples_reach_every_accessor_call_of_the_readers(recorded):
    """A key added to a reader without an example that reaches it (in problems/ or docs/examples/) would be
    missing from the reference: every accessor call must be seen while recording."""
    calls = _accessor_calls()
    assert len(calls) > 250  # the scan finds the readers (about 290 calls)
    seen = {f.site for fs in recorded.values() for f in fs}
    unreached = [c for c in calls if not any(f"{c[0]}:{line}" in seen for line in range(c[1], c[2] + 1))]
    assert not unreached, ("accessor calls no example reaches; add the key to an example under docs/examples/: "
                           f"{unreached}")


# has() questions about keys that are never valid in a kind: they only give a better message
NEVER_VALID = {"plan": {"kind", "task.via[].foot_m"}, "stroke": {"task", "transcription.degree"},
               "gait": {"transcription.degree"}}


def test_every_kind_s_examples_give_every_optional_key_its_reader_asks_about(recorded):
    """An optional key is read only when given: each kind's examples must give every key its reader asks
    about with has() (a shared block's key that one kind's examples never reach would be missing from that
    kind's reference even though another kind's examples reach the call)."""
    gaps = {}
    for kind, fields in recorded.items():
        read = {f.path for f in fields if f.form != ASKED}
        asked = {f.path for f in fields if f.form == ASKED and f.path not in NEVER_VALID.get(kind, set())}
        if asked - read:
            gaps[kind] = sorted(asked - read)
    assert not gaps, f"optional keys no example of the kind gives (add them under docs/examples/): {gaps}"


def test_docs_problem_files_is_the_generators_output():
    path = ROOT / "docs" / "problem-files.md"
    assert path.read_text() == markdown(), (
        "docs/problem-files.md differs from the readers; regenerate it with "
        "`python -m crabster_plan schema --markdown docs/problem-files.md`")


def test_the_reference_takes_forms_bounds_and_defaults_from_the_validators():
    rows = {r.path: r for r in reference_rows("plan")}
    iv = rows["transcription.intervals"]
    assert (iv.form, iv.default) == (f"integer in [2, {MAX_INTERVALS}]", "50")
    assert rows["transcription.degree"].form == f"integer in [1, {MAX_RADAU_DEGREE}]"
    assert rows["objective[].term"].form.startswith("one of drag_energy, effort")
    assert rows["task.via[].time_fraction"].form == "number in [0, 1]"
    assert rows["task.duration.min_s"].unit == "s"
    assert rows["fluid.current_m_s"].unit == "m/s"
    assert rows["task.start.q_deg"].form == "list of numbers, one per joint"
    assert rows["bounds.torque_margin"].form == "number in (0, 1]"
    # what the reference says is what the reader does: the documented default is the value read
    node = Node({"transcription": {}}, "x.yaml")
    from crabster_plan.ocp.blocks import parse_transcription
    assert parse_transcription(node, intervals=50, min_intervals=2)[2] == 50
    with pytest.raises(InputError, match=r"from 2 to 1000"):
        parse_transcription(Node({"transcription": {"intervals": MAX_INTERVALS + 1}}, "x.yaml"), 50, 2)
    robot = {r.path: r for r in reference_rows("robot")}
    assert robot["legs[].joints[].link.com_m"].default == "[0, 0, 0]"
    from crabster_plan.model.robot import _parse_inertia
    point = _parse_inertia(Node({"mass_kg": 2.0}, "x.yaml", "link"))  # the documented defaults: a point mass
    assert point.mass == 2.0 and point.com == (0.0, 0.0, 0.0) and not any(map(any, point.inertia))


def test_recording_generalises_list_indices_and_user_named_keys():
    node = Node({"legs": [{"name": "a"}, {"name": "b"}], "guess": {"a": {"x_m": 1.0}}}, "f.yaml")
    with recording() as fields:
        for leg in node.children("legs", doc="legs"):
            leg.string("name", doc="its name")
        g = node.child("guess", doc="guess").child("a", name="<leg name>", doc="per leg")
        g.number("x_m", doc="x")
        node.has("y_s")
    rows = merge(fields)
    assert [r.path for r in rows] == ["legs", "legs[].name", "guess", "guess.<leg name>", "guess.<leg name>.x_m"]
    assert rows[-1].unit == "m" and rows[1].default == "required"
    assert len([f for f in fields if f.path == "legs[].name"]) == 2 and len(rows) == 5
    with recording() as outside:
        pass
    node.number("nothing_s", 1.0)
    assert outside == []  # nothing is recorded outside the block


def test_every_example_file_is_valid_for_its_kind():
    from crabster_plan.campaign.spec import expand, load_campaign
    from crabster_plan.model.urdf import sidecar_path

    examples = sorted((ROOT / "docs" / "examples").glob("*.yaml"))
    assert len(examples) >= 8
    used = {p for kind in KINDS for p in example_files(kind)}
    used |= {sidecar_path(p) for p in used if p.suffix == ".urdf"}  # a URDF example is read with its sidecar
    assert set(examples) <= used, "an example under docs/examples/ matches no kind's examples"
    for path in (ROOT / "docs" / "examples").glob("campaign*.yaml"):
        assert expand(load_campaign(path))


def test_schema_command_prints_every_kind():
    out = subprocess.run([sys.executable, "-m", "crabster_plan", "schema", "plan", "robot"], capture_output=True,
                         text=True, cwd=ROOT, check=True).stdout
    assert "task.via[].time_s" in out and "legs[].joints[].dh.a_m" in out
    bad = subprocess.run([sys.executable, "-m", "crabster_plan", "schema", "plann"], capture_output=True,
                         text=True, cwd=ROOT)
    assert bad.returncode == 2 and "unknown kind 'plann'" in bad.stderr
    assert Path(ROOT / "docs" / "problem-files.md").is_file()


def test_merge_places_a_key_one_example_gives_where_its_reader_reads_it():
    """Two files of one reader: the second gives an optional key (``leg``) and a new key of a block
    (``task.via``); each lands where the reader reads it, not at the end, and children stay under their block."""
    def read(data):
        node = Node(data, "f.yaml")
        node.string("robot", doc="r")
        if node.has("leg"):
            node.string("leg", doc="l")
        task = node.child("task", doc="t")
        task.number("duration_s", doc="d")
        if task.has("via"):
            task.children("via", doc="v")[0].number("time_s", doc="vt")
        node.number("tail", 0.0, doc="x")

    with recording() as fields:
        read({"robot": "a", "task": {"duration_s": 1.0}})
        read({"robot": "a", "leg": "rear", "task": {"duration_s": 1.0, "via": [{"time_s": 0.5}]}})
    assert [r.path for r in merge(fields)] == ["robot", "leg", "task", "task.duration_s", "task.via",
                                              "task.via[].time_s", "tail"]
