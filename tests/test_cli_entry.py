"""The console entry (:func:`crabster_plan.cli.entry`): it ends the process without the interpreter's teardown, so
what the teardown would have done must still happen: every line delivered through a pipe, the command's exit
code, the ``atexit`` handlers and the non-daemon threads finished, an idle thread pool's worker stopped (without
``threading``'s exit hooks it waits for work forever: the command hung)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from crabster_plan.cli import main

ROOT = Path(__file__).resolve().parents[1]
SCARA = str(ROOT / "problems" / "robots" / "scara_paper.yaml")

# a command run through entry() with an atexit handler (prints to stdout) and a non-daemon thread (to stderr, when
# the command may or may not have finished) that must both have run when the process ends
_CHILD = """
import atexit, concurrent.futures, sys, threading, time
sys.argv = ["crabster-plan", *sys.argv[1:]]
def late():
    time.sleep(0.3)
    print("thread finished", file=sys.stderr, flush=True)
threading.Thread(target=late).start()
# an idle thread-pool worker left running, as the parallel compiles leave one: it stops on threading's exit hook
pool = concurrent.futures.ThreadPoolExecutor(1)
pool.submit(time.sleep, 0).result()
atexit.register(lambda: print("atexit ran"))
from crabster_plan.cli import entry
entry()
"""


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", _CHILD, *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=60)


def test_entry_delivers_the_whole_output_and_runs_the_exit_handlers(tmp_path, capsys):
    # 500 states of JSON through a pipe: more than a pipe's buffer, all of it must arrive and parse
    rows = ["q1,q2,q3,qd1,qd2,qd3"] + [f"{k % 7 * 5},{k % 5 * 10},{k % 3 * 15},{k % 4},1,0" for k in range(500)]
    (tmp_path / "states.csv").write_text("\n".join(rows) + "\n")
    r = _run("torque", SCARA, "--states", str(tmp_path / "states.csv"), "--json")
    assert r.returncode == 0, r.stderr
    # (an empty compile cache may add progress lines)
    assert "thread finished" in r.stderr.splitlines() and "Traceback" not in r.stderr
    lines = r.stdout.splitlines()
    assert lines[-1] == "atexit ran"
    data = json.loads("\n".join(lines[:-1]))
    # the same numbers, to the last digit printed, as the command run in this process through main()
    assert main(["torque", SCARA, "--states", str(tmp_path / "states.csv"), "--json"]) == 0
    assert data == json.loads(capsys.readouterr().out)
    assert len(data) == 500


def test_entry_keeps_the_exit_code_of_a_bad_input():
    r = _run("validate", str(ROOT / "problems" / "no_such_problem.yaml"))
    assert r.returncode == 2
    error = "crabster-plan: error: " + str(ROOT / "problems" / "no_such_problem.yaml") + ": YAML file not found"
    assert sorted(r.stderr.splitlines()) == sorted([error, "thread finished"])  # validate compiles nothing
    assert r.stdout.splitlines() == ["atexit ran"]
