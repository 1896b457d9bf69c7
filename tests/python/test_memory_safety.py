"""No sequence of public calls reads or writes freed memory or crashes the interpreter.

Each script runs in a subprocess, so that a crash fails its test instead of killing pytest; under
tests/sanitize.sh the subprocesses inherit AddressSanitizer and UndefinedBehaviorSanitizer, which
turn any invalid access into a failure even where it would not crash.
"""
import os
import pathlib
import subprocess
import sys
import textwrap

import pytest

HERE = pathlib.Path(__file__).resolve().parent


def run_script(body, tmp_path, timeout=600):
    """Run `body` with Debian's Python, healdem from this test session's path; return stdout."""
    script = tmp_path / "script.py"
    script.write_text("import sys\nsys.path[:0] = " + repr([str(HERE)] + sys.path[:3]) + "\n" + textwrap.dedent(body))
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=timeout,
                          env=dict(os.environ), cwd=tmp_path)
    assert done.returncode == 0, f"exit {done.returncode}\n{done.stdout[-3000:]}\n{done.stderr[-5000:]}"
    return done.stdout


def test_contact_views_held_across_rebuilds_are_snapshots(tmp_path):
    """The review's first reproducer: contact arrays taken before a run that rebuilds the neighbour
    list, written after it, then another run. They are read-only copies: the write is refused."""
    out = run_script("""
        import numpy as np, healdem
        from scenes import engines, lattice_in_box
        s = lattice_in_box(6, gap=0.02, velocity=0.02, material=healdem.HealMat(kc=0.0))
        s.engines = engines()
        s.run(10)
        dm, xi, pairs = s.contact_delta_max, s.contact_xi, s.contact_pairs
        rebuilds = s.engines[1].rebuilds
        s.run(20000)
        assert s.engines[1].rebuilds > rebuilds, "the run must rebuild the list for this test to mean anything"
        for a in (dm, xi, pairs):
            try:
                a[...] = 7
            except ValueError as e:
                assert "read-only" in str(e)
            else:
                raise AssertionError("a write into a contact snapshot was accepted")
        assert dm.shape[0] == pairs.shape[0] == xi.shape[0]  # still the old, consistent snapshot
        s.run(2000)
        print("ok", s.step)
    """, tmp_path)
    assert "ok 22010" in out


def test_particle_view_held_across_add_spheres_keeps_its_memory(tmp_path):
    """The second reproducer: scene.pos taken before add_spheres of 20000 more particles, written
    after it, then the interpreter exits. The view keeps the arrays it showed: it reads the old
    positions, a write into it does not reach the scene, and nothing is freed under it."""
    out = run_script("""
        import numpy as np, healdem
        s = healdem.Scene()
        s.add_material(healdem.HealMat())
        s.add_spheres([[0.0, 0.0, 0.0], [0.02, 0.0, 0.0]], [0.005, 0.005])
        pos, vel, kc = s.pos, s.vel, s.kc
        before = pos.copy()
        grid = (np.arange(28) * 0.011 + 0.05)
        more = np.array(np.meshgrid(grid, grid, grid, indexing="ij")).reshape(3, -1).T[:20000]
        s.add_spheres(more, np.full(len(more), 0.005))
        assert s.n == 20002 and pos.shape == (2, 3)
        np.testing.assert_array_equal(pos, before)     # what it showed when the add came
        pos[:] = 7.0
        vel[:] = 1.0
        kc[:] = 3.0
        assert (s.pos[:2] == before).all() and (s.vel == 0).all() and (s.kc == 1.0).all()
        fresh = s.pos                                  # a new view reaches the new arrays
        fresh[0, 0] = 0.001
        assert s.pos[0, 0] == 0.001
        del s                                          # views outlive the scene
        print("ok", fresh[0, 0], pos.sum())
    """, tmp_path)
    assert "ok 0.001 42.0" in out


def test_random_sequences_of_public_calls(tmp_path):
    """A seeded random walk through the public API: adding spheres, runs with frequent rebuilds on
    1 and 2 threads, reads and writes of every view, contact snapshots, save and load, engine list
    edits and refused calls. Refusals (ValueError, TypeError, RuntimeError) are fine; a crash,
    or under the sanitizers any invalid access, is not."""
    out = run_script("""
        import numpy as np, healdem
        from scenes import engines

        rng = np.random.default_rng(7)
        allowed = (ValueError, TypeError, RuntimeError, IndexError)
        views = []
        done = {"runs": 0, "steps": 0, "loads": 0, "adds": 0}

        def fresh_scene():
            s = healdem.Scene()
            s.add_material(healdem.HealMat())
            s.set_box([0, 0, 0], [0.12] * 3)
            s.add_spheres([[0.03, 0.03, 0.03]], [0.005])
            s.engines = engines(collider=healdem.Collider(rebuild_every=int(rng.integers(1, 20))), adopt=True)
            s.log = None
            return s

        def add(s):
            k = int(rng.integers(1, 40))
            pos = rng.uniform(0.012, 0.108, (k, 3))
            s.add_spheres(pos, rng.uniform(0.004, 0.006, k), velocities=0.01 * rng.standard_normal((k, 3)))
            done["adds"] += 1

        def run(s):
            s.threads = int(rng.integers(1, 3))
            steps = int(rng.integers(1, 300))
            s.run(steps)
            done["runs"] += 1
            done["steps"] += steps

        def touch_views(s):
            name = str(rng.choice(["pos", "vel", "angvel", "force", "torque", "radius", "mass", "kc", "healed",
                                   "material"]))
            views.append((s, s.n, getattr(s, name)))
            scene, n, old = views[int(rng.integers(len(views)))]
            if old.size:
                flat = old.reshape(-1)
                k = int(rng.integers(flat.size))
                if scene is s and n == s.n:
                    flat[k] = flat[k]           # a live view: leave the scene valid
                else:
                    flat[k] = 7                 # a view of another scene, or held across add_spheres
            if s.n and rng.random() < 0.3:
                s.vel[int(rng.integers(s.n))] *= 0.5
            for name in ("contact_pairs", "contact_delta_max", "contact_xi"):
                views.append((None, 0, getattr(s, name)))
            for scene, n, a in views[-30:]:
                if scene is None and a.size:
                    try:
                        a.reshape(-1)[-1] = 7   # a contact snapshot: read-only
                    except ValueError:
                        pass

        def save_load(s):
            path = "state.hdem"
            s.save(path)
            back = healdem.Scene.load(path)
            back.log = None
            done["loads"] += 1
            return back

        def edit_engines(s):
            e = s.engines
            r = rng.random()
            if r < 0.3:
                e.append(healdem.Recorder(interval=int(rng.integers(1, 50))))
            elif r < 0.5 and len(e) > 6:
                del e[-1]
            elif r < 0.6:
                e.insert(0, healdem.NewtonIntegrator())  # refused when the next run starts
            elif r < 0.7:
                e.append(object())                       # refused at once
            else:
                s.engines = engines()

        spare = fresh_scene()

        def bad_calls(s):
            r = healdem.Recorder()
            for call in (lambda: r.record(s), lambda: r.record(spare), lambda: s.box_length(int(rng.integers(-5, 9))),
                         lambda: s.material.__setitem__(0, int(rng.integers(-3, 10**6))) if s.n else None,
                         lambda: s.time_step(), lambda: setattr(spare, "engines", s.engines), lambda: spare.run(1),
                         lambda: s.run(3, until=lambda: r.clear() or s.engines[-1].clear() or False, check_every=1),
                         lambda: s.run(-1), lambda: s.run(until=True), lambda: setattr(s, "dt", -1.0),
                         lambda: s.add_spheres([[np.nan, 0, 0]], [0.005]), lambda: healdem.Scene.load("."),
                         lambda: s.wall("q+"), lambda: s.run(5, until=lambda: s.add_spheres([[0.06] * 3], [0.005]))):
                try:
                    call()
                except allowed:
                    pass

        s = fresh_scene()
        actions = [add, run, touch_views, edit_engines, bad_calls]
        for it in range(1500):
            r = rng.random()
            try:
                if r < 0.08:
                    s = save_load(s)
                elif r < 0.1:
                    s = fresh_scene()
                else:
                    actions[int(rng.integers(len(actions)))](s)
            except allowed:
                if rng.random() < 0.2:
                    s = fresh_scene()
        print("ok", done)
    """, tmp_path)
    last = out.splitlines()[-1]
    assert last.startswith("ok"), out[-2000:]
    done = eval(last[3:])
    print(done)
    assert done["runs"] >= 60 and done["steps"] >= 8000 and done["loads"] >= 30 and done["adds"] >= 50, done
