# Run by test_yade.py: `yade -n -x live.py OUT.json`. A healdem scene driven from YADE's engine
# list by healdem.yade.attach: O.run(n) advances it, O.bodies follows, until() pauses YADE.
import json
import sys

import numpy as np

import healdem as hd
import healdem.yade as hy
from yade import O, plot

s = hd.Scene()
s.add_material(hd.HealMat(mu=0.0, kc=0.0))
g = (np.arange(3) + 0.5) * 0.012
pos = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
s.add_spheres(pos, np.full(len(pos), 0.005), velocities=np.tile([0.002, 0.0, -0.001], (len(pos), 1)))
s.set_box([0, 0, 0], [0.036] * 3)
s.engines = hy.default_engines(s)
s.log = None
s.healed[4] = 1  # one particle marked healed: it must come out red
live = hy.attach(s, O, steps=50, until=lambda: s.step >= 400,
                 record=lambda: {"t_us": s.time, "x0_mm": float(s.pos[0, 0])})
out = {"engines": [type(e).__name__ for e in O.engines], "steps_after_attach": s.step}
O.run(3, True)
out["steps_after_3"] = s.step
out["iter_after_3"] = O.iter
b0 = hy.spheres_of(O)[0]
out["yade_pos0_m"] = list(b0.state.pos)
out["healdem_pos0_mm"] = s.pos[0].tolist()
out["yade_time_s"] = O.time
out["healdem_time_us"] = s.time
O.run(100, True)  # until() pauses at step 400
out["steps_at_pause"] = s.step
out["plot_rows"] = len(plot.data["t_us"])
out["colors"] = [list(b.shape.color) for b in hy.spheres_of(O)[3:5]]
out["healed_color"] = list(hy.HEALED_COLOR)
live.detach()
out["engines_after_detach"] = len(O.engines)
with open(sys.argv[1], "w") as f:
    json.dump(out, f)
