"""Every exit from a run releases every thread (pkg/core/Team.hpp): each error a run can raise, in
each kind of team (one thread; two asked but one allowed by OMP_THREAD_LIMIT; two, with all but
one parked by the crowding rule; two stepping), ends the run with that error, in Python, without
a hang or an abort, and the scene runs again afterwards. Each case runs in a child process with a
timeout, so a hang fails the test instead of stalling the suite."""
import os
import subprocess
import sys
import textwrap

import pytest

import healdem

TIMEOUT_S = 120  # a hang fails the case
HERE = os.path.dirname(os.path.abspath(__file__))
PACKAGE = os.path.dirname(os.path.dirname(os.path.abspath(healdem.__file__)))

TEAMS = {  # threads, environment
    "one_thread": (1, {}),
    "omp_limit_1": (2, {"OMP_THREAD_LIMIT": "1"}),
    "crowded": (2, {"HEALDEM_CROWDING": "always"}),
    "two_stepping": (2, {"HEALDEM_CROWDING": "never"}),
}

# What the until callback does once the team is what the case wants (after 2 windows of 128
# steps, when the crowding rule has parked a thread): the error it leads to, raised by run.
FAULTS = {
    "too_fast": ("s.vel[0] = [1e3, 0, 0]", "UnstableRunError", "in one step"),
    "beyond_wall": ("s.pos[0] = [-0.01, 0.03, 0.03]", "UnstableRunError", "wall"),
    "non_finite": ("s.pos[0] = [float('nan'), 0.03, 0.03]", "UnstableRunError", "non-finite"),
    "callback_raises": ("raise KeyError('from the callback')", "KeyError", "from the callback"),
    "radius_changed": ("s.radius[0] *= 1.5", "RuntimeError", "radii"),
    "ctrl_c": ("os.kill(os.getpid(), signal.SIGINT)", "KeyboardInterrupt", ""),
}

CHILD = textwrap.dedent("""
    import sys
    sys.path[:0] = [{package!r}, {here!r}]  # the parent's healdem (this build's), its scenes
    import os, signal
    signal.signal(signal.SIGINT, signal.default_int_handler)  # Ctrl-C as at a terminal (CI may start us with it ignored)
    import healdem, scenes
    s = scenes.lattice_in_box(4, velocity=0.001)
    s.engines = scenes.engines()
    s.log = None
    s.threads = {threads}
    s.dt = 1e-5
    calls = [0]
    def until():
        calls[0] += 1
        if calls[0] == 3:
            {fault}
        return False
    try:
        s.run(100000, until=until, check_every=128)
        print("NO ERROR")
    except BaseException as e:
        print("RAISED", type(e).__name__, str(e).replace(chr(10), " "))
    print("DROPS", s.crowded_drops)
    # The scene is whole and runs again (its threads were released).
    s2 = scenes.lattice_in_box(3, velocity=0.001)
    s2.engines = scenes.engines()
    s2.log = None
    s2.threads = {threads}
    s2.run(300)
    print("RAN_AGAIN", s2.step)
""")


@pytest.mark.parametrize("fault", FAULTS)
@pytest.mark.parametrize("team", TEAMS)
def test_every_error_ends_the_run_in_every_team(team, fault):
    threads, env = TEAMS[team]
    code, error, words = FAULTS[fault]
    child = CHILD.format(package=PACKAGE, here=HERE, threads=threads, fault=code)
    out = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=TIMEOUT_S,
                         env={**os.environ, **env})
    assert out.returncode == 0, f"the child died (status {out.returncode}): {out.stderr[-2000:]}"
    lines = dict(line.split(" ", 1) for line in out.stdout.splitlines() if " " in line)
    assert lines.get("RAISED", "").startswith(error), out.stdout
    assert words in lines["RAISED"], out.stdout
    if team == "crowded":
        assert int(lines["DROPS"]) > 0, "the crowding rule was to park a thread before the fault"
    else:
        assert int(lines["DROPS"]) == 0
    assert lines.get("RAN_AGAIN") == "300"


def test_an_unknown_crowding_mode_is_refused():
    child = CHILD.format(package=PACKAGE, here=HERE, threads=2, fault="pass")
    out = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=TIMEOUT_S,
                         env={**os.environ, "HEALDEM_CROWDING": "sometimes"})
    assert "HEALDEM_CROWDING = 'sometimes' is invalid" in out.stdout
