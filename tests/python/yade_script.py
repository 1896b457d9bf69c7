# Run by test_install.py as `yade -n -x tests/python/yade_script.py`: healdem inside YADE's
# interpreter, next to YADE's own objects.
import math

import healdem

mat = healdem.HealMat(gamma_n=0.0, gamma_t=0.0, kc=0.0)
m12 = mat.density * 4 / 3 * math.pi * 0.005**3 / 2
tester = healdem.LawTester(mat, mat, dt=math.pi * math.sqrt(m12 / mat.k2) / 2000)
e, _ = tester.restitution(0.5)
print("HEALDEM_IN_YADE", healdem.__file__, "e=%.6f" % e, "O.dt=%g" % O.dt)  # noqa: F821 (YADE's O)
