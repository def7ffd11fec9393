"""The examples run: the README's quick start and the overhead measurement (small)."""

import pathlib
import subprocess
import sys

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


def run(script, *args, cwd):
    done = subprocess.run([sys.executable, str(EXAMPLES / script), *args], capture_output=True,
                          text=True, cwd=cwd, timeout=600)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_quickstart(tmp_path):
    out = run("quickstart.py", cwd=tmp_path)
    assert "SCARA: 1.09" in out and "UR5:" in out
    assert (tmp_path / "ur5-out" / "summary.json").is_file()


def test_overhead_measurement_runs(tmp_path):
    out = run("overhead.py", "--repeats", "2", "--batch", "4", cwd=tmp_path)
    assert "overhead" in out and "numpy callback" in out
