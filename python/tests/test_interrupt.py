"""Ctrl-C (SIGINT) during a long solve, a callback-robot solve and a batch: each raises
KeyboardInterrupt within a few seconds, not when the work ends (issue 21)."""

import signal
import subprocess
import sys
import textwrap
import time

import pytest

from conftest import EXAMPLES

# A UR5 circle with torque variation on 20 001 points: about 12 s of solving on this machine.
LONG_PROBLEM = textwrap.dedent(f"""
    import pathlib, ctopp
    text = (pathlib.Path({str(EXAMPLES)!r}) / "ur5_circle.toml").read_text()
    text = text.replace("points = 1001", "points = 20001") + "[objective]\\ntorque_variation = 1.0\\n"
    problem = ctopp.Problem.from_toml_str(text, {str(EXAMPLES)!r})
""")

# A callback robot (numpy dynamics) on 50 001 points: about 11 s of Python calls.
CALLBACK_PROBLEM = textwrap.dedent("""
    import ctopp, scara_dynamics
    from conftest import SEED_TORQUE, scara_spline
    robot = ctopp.Robot.from_inverse_dynamics(scara_dynamics.inverse_dynamics, 4)
    problem = ctopp.Problem(robot, scara_spline(), torque=SEED_TORQUE, grid_points=50001)
""")

READY = "print('ready', flush=True)\n"
CASES = {
    "single": LONG_PROBLEM + READY + "problem.solve()\n",
    "callback": CALLBACK_PROBLEM + READY + "problem.solve()\n",
    "batch": LONG_PROBLEM + READY + "ctopp.solve_many([problem, problem, problem], workers=2)\n",
}

# The work must take longer than this without the interrupt, else the test proves nothing.
SIGNAL_AFTER_S = 2.0
ALLOWED_S = 4.0


def run_and_interrupt(code):
    script = code + "print('finished', flush=True)\n"
    child = subprocess.Popen(
        [sys.executable, "-c", script],
        cwd=str(EXAMPLES.parent / "python" / "tests"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert child.stdout.readline().strip() == "ready", child.communicate()[1]
    time.sleep(SIGNAL_AFTER_S)
    assert child.poll() is None, "the work ended before the signal: make it longer"
    sent = time.monotonic()
    child.send_signal(signal.SIGINT)
    try:
        out, err = child.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        child.kill()
        child.communicate()
        pytest.fail("the child did not end within 30 s of SIGINT")
    return time.monotonic() - sent, out, err


@pytest.mark.parametrize("case", sorted(CASES))
def test_ctrl_c_ends_a_long_solve_promptly(case):
    took, out, err = run_and_interrupt(CASES[case])
    assert "KeyboardInterrupt" in err, err
    assert "finished" not in out
    assert took < ALLOWED_S, f"{case}: ended {took:.1f} s after SIGINT\n{err}"


# SIGINT from a timer thread of the child itself; after KeyboardInterrupt the child counts the
# OS threads named "ctopp-solve" (Rust threads are not in threading.enumerate()) and the Python
# threads left.
JOIN_CHECK = textwrap.dedent("""
    import os, signal, threading

    def solve_threads():
        names = []
        for task in os.listdir("/proc/self/task"):
            try:
                with open(f"/proc/self/task/{task}/comm") as f:
                    names.append(f.read().strip())
            except OSError:
                pass
        return sum(name == "ctopp-solve" for name in names)

    timer = threading.Timer(SIGNAL_AFTER_S, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        WORK
        print("finished", flush=True)
    except KeyboardInterrupt:
        timer.join()
        print("interrupted", solve_threads(), len(threading.enumerate()), flush=True)
""")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/task")
@pytest.mark.parametrize("case", sorted(CASES))
def test_ctrl_c_leaves_no_solve_running(case):
    setup, work = CASES[case].split(READY)
    script = setup + JOIN_CHECK.replace("SIGNAL_AFTER_S", str(SIGNAL_AFTER_S)).replace(
        "WORK", work.strip()
    )
    child = subprocess.run(
        [sys.executable, "-c", script],
        cwd=str(EXAMPLES.parent / "python" / "tests"),
        capture_output=True,
        text=True,
        timeout=60,
    )
    words = child.stdout.split()
    assert words[:1] == ["interrupted"], child.stdout + child.stderr
    # the solve thread was joined (the library stopped at its cancel token), and only the
    # main Python thread is left
    assert words[1:] == ["0", "1"], f"{case}: {child.stdout}"
