# One job of a yade-batch sweep (scripts/yade/heal_sweep.table; run by scripts/yade/run_batch.py):
#     yade-batch --job-threads 1 scripts/yade/heal_sweep.table scripts/yade/batch_heal.py
# Parameters from the table's line (healdem units): alpha [-], tau_d [µs], k_sh [mg/µs²]; and,
# if the table has them, n (spheres), strain [-], tau_cos [µs], pack_time [µs]. Without a table
# (plain `yade batch_heal.py`) the defaults below run. Writes <description>.json beside the log and
# prints HEALDEM_BATCH_JOB_OK as its last line: run_batch.py counts a job without it as failed.
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
import heal_sample  # noqa: E402

from yade.utils import readParamsFromTable  # noqa: E402

readParamsFromTable(alpha=0.9, tau_d=0.004, k_sh=5.0, n=125, strain=0.03, tau_cos=32.0, pack_time=4.0, seed=1,
                    noTableOk=True)
from yade import O  # noqa: E402
from yade.params import table as t  # noqa: E402

description = O.tags["description"] if "description" in O.tags.keys() else "no_table"  # set by readParamsFromTable; O.reset() clears it
heal_sample.make_sample(int(t.n), int(t.seed))
scene, rows = heal_sample.pack_and_compress(alpha=t.alpha, tau_d=t.tau_d, k_sh=t.k_sh, tau_cos=t.tau_cos,
                                            strain=t.strain, pack_time=t.pack_time)
stress = [r["stress_over_sigma0"] for r in rows]
peak = max(range(len(stress)), key=stress.__getitem__)
result = {"description": description, "alpha": t.alpha, "tau_d": t.tau_d, "k_sh": t.k_sh, "n": scene.n,
          "sigma_max_over_sigma0": stress[peak], "strain_at_peak": rows[peak]["strain"],
          "healed_particles": rows[-1]["healed_particles"], "healing_events": rows[-1]["healing_events"],
          "steps": scene.step}
name = f"{description}.json"
with open(name + ".tmp", "w") as f:
    json.dump(result, f)
os.replace(name + ".tmp", name)
print("HEALDEM_BATCH_JOB_OK", json.dumps(result))
