import sys, json, numpy as np
sys.path.insert(0, "build/python")  # a build of dd81a7c
import healdem as hd
s = hd.Scene()
s.add_material(hd.HealMat(kc=0.7, mu=0.4, k1=2.0, k2=4.5, kt=0.8, gamma_n=4e-5, gamma_t=2e-5, phi_f=0.06, density=2.2))
s.add_material(hd.HealMat(kc=0.0, mu=0.0))
g = (np.arange(3) + 0.5) * 0.0098
pos = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
rng = np.random.default_rng(3)
s.add_spheres(pos, np.full(27, 0.005), material=0, velocities=0.002 * rng.standard_normal((27, 3)))
s.set_box([0, 0, 0], [0.0294] * 3, mu=0.3, kc=0.2)
for w in s.walls:
    if w.name == "z+":
        w.set_motion(hd.Schedule.table([0.0, 1.0], [w.position, w.position - 0.001]))
    elif w.name == "x+":
        w.fix()
    else:
        w.set_pressure(hd.Schedule.cosine_ramp(0.0, 0.05, 0.0, 0.01), mass=0.5)
rec = hd.Recorder(interval=50)
s.engines = [hd.ForceResetter(), hd.Collider(skin=0.0011, rebuild_every=7), hd.InteractionLoop(adopt_overlaps=True),
             hd.BackgroundDamping(gamma_b=3e-4, gamma_br=6e-5), hd.WallController(), hd.NewtonIntegrator(), rec]
s.dt = 4e-6
s.run(600)
s.save("tests/data/state_before_field_tables.hdem")
print(s, s.n_contacts, len(rec.table()["t"]))
