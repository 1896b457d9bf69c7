"""The convergence plots of doc/stability.md: how results converge as Δt halves.

    /usr/bin/python3 scripts/convergence_figure.py        # under a minute; writes doc/figures/convergence.png

(a) one contact oscillating on its reversible limit branch, without and with its dashpot, against
    the analytic (damped) oscillator;
(b) the energy balance's residual (doc/energy.md) of an oblique adhesive, frictional collision and
    of a sphere on a pressure-controlled wall, over the kinetic energy;
(c) a 64-particle tablet compressed at τcos = 8 µs to ε = 0.01: the mean axial stress, each Δt
    against Δt/2.
The slopes 1 and 2 are drawn for reference; tests/python/test_stability.py and test_energy.py
assert the orders.
"""
from __future__ import annotations

import math
import pathlib
import tempfile

import numpy as np

import healdem as hd
from healdem import compression, tablet
from healdem.io import atomic_path

ROOT = pathlib.Path(__file__).resolve().parents[1]
A = 0.005  # radius [mm]
PAPER_DT = 5e-6


def tracked_engines():
    return [hd.ForceResetter(), hd.Collider(), hd.InteractionLoop(), hd.WallController(), hd.NewtonIntegrator(),
            hd.EnergyTracker()]


def oscillator(dt, zeta, periods=2.0, grid=2e-5):
    """A pair adopted just past δ* at rest stays on the linear limit branch k2 (δ − δf) with the
    dashpot γ = 2ζ√(k2 m12): |δ(T) − δf − x(T)| against the damped oscillator's x(t)."""
    m12 = 2.0 * 4 / 3 * math.pi * A**3 / 2
    gamma = zeta * 2 * math.sqrt(5.0 * m12)
    mat = hd.HealMat(k1=1.5, k2=5.0, kc=50.0, gamma_n=gamma, gamma_t=0.0, mu=0.0)
    delta_f = mat.phi_f * A
    amp = mat.k2 * delta_f / (mat.k2 - mat.k1) * (1 + 1e-6) - delta_f
    omega = math.sqrt(mat.k2 / m12)
    wd = omega * math.sqrt(1 - zeta**2)

    def x(t):
        return amp * math.exp(-zeta * omega * t) * (math.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * math.sin(wd * t))

    # The integrator's velocities live at half steps: the exact approach rate ẋ(−Δt/2), so that the
    # start costs no order.
    v_half = -amp * omega / math.sqrt(1 - zeta**2) * math.exp(zeta * omega * dt / 2) * math.sin(-wd * dt / 2)
    s = hd.Scene()
    s.add_material(mat)
    s.add_spheres([[0, 0, 0], [2 * A - delta_f - amp, 0, 0]], [A, A],
                  velocities=[[v_half / 2, 0, 0], [-v_half / 2, 0, 0]])
    s.engines = [hd.ForceResetter(), hd.Collider(), hd.InteractionLoop(adopt_overlaps=True), hd.WallController(),
                 hd.NewtonIntegrator()]
    s.log = None
    s.dt = dt
    steps = int(round(round(periods * 2 * math.pi / wd / grid) * grid / dt))
    s.run(steps)
    return abs(2 * A - (s.pos[1, 0] - s.pos[0, 0]) - delta_f - x(steps * dt)) / amp


def residual(scene_of, dt, duration=0.01):
    s = scene_of(dt)
    s.engines.append(hd.Recorder(interval=1, energy=True))
    s.run(int(duration / dt))
    f = s.engines[-1].frame()
    return float(np.abs(f.energy_residual).max() / (f.ekin_trans + f.ekin_rot).max())


def oblique(dt):
    s = hd.Scene()
    s.add_material(hd.HealMat(kc=0.5))
    s.add_spheres([[0, 0, 0], [0.0096, 0.003, 0]], [A, A], velocities=[[0.005, 0.003, 0], [-0.005, -0.003, 0]])
    s.engines = tracked_engines()
    s.log = None
    s.dt = dt
    return s


def on_wall(dt):
    s = hd.Scene()
    s.add_material(hd.HealMat(kc=0.5))
    s.add_spheres([[0.02, 0.02, A + 2e-5]], [A], velocities=[[0.001, 0, -0.01]])
    s.set_box([0, 0, 0], [0.04] * 3, mu=0.3, kc=1.0)
    s.wall("z-").set_pressure(hd.Schedule.constant(1e-3))
    s.engines = tracked_engines()
    s.log = None
    s.dt = dt
    return s


def tablet_stress(folder, dt, tau=8.0, strain=0.01):
    s, p = tablet.load_tablet(folder)
    s.log = None
    params = compression.CompressionParams(tau_cos=tau, dt=dt)
    ref = compression.setup(s, params, p)
    record_dt = 2e-5  # the same instants for every Δt (a multiple of each)
    rec = hd.Recorder(interval=int(round(record_dt / dt)))
    s.engines.append(rec)
    t_end = tau / (2 * math.pi) * math.acos(1 - strain * ref["L0"] / params.a_cos)
    s.run(int(round(round(t_end / record_dt) * record_dt / dt)))
    t = rec.table()
    return float(np.mean(0.5 * (t["x-_stress"] + t["x+_stress"])))


def main():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    dts = PAPER_DT * 2.0 ** np.arange(2, -4, -1)  # 2e-5 ... 6.25e-7

    ax = axes[0]
    for label, zeta in (("undamped", 0.0), ("dashpot, ζ = 0.1", 0.1)):
        ax.loglog(dts, [oscillator(dt, zeta) for dt in dts], "o-", label=label)
    ax.set_title("(a) one contact on its linear branch k2", fontsize=10)
    ax.set_ylabel("|δ(T) − analytic| / amplitude, T = 2 periods")

    ax = axes[1]
    for label, case in (("oblique collision (contact, δmax, adhesion, sliding, spin)", oblique),
                        ("sphere on a pressure wall (adhesive, frictional)", on_wall)):
        ax.loglog(dts, [residual(case, dt) for dt in dts], "o-", label=label)
    ax.set_title("(b) energy residual / max kinetic energy", fontsize=10)
    ax.set_ylabel("max |energy_residual| / max K")

    ax = axes[2]
    with tempfile.TemporaryDirectory() as d:
        tablet.prepare(d, progress=False, n=64, seed=3, t_max1=2.0, t_max2=2.0, t0=0.5, tr1=0.7, tr2=0.2, tr3=0.2)
        coarse = dts[:4]  # 2e-5 ... 2.5e-6 (below it a contact event falls otherwise: a jump of 1e-4)
        means = np.array([tablet_stress(d, dt) for dt in coarse])
    ax.loglog(coarse[:-1], np.abs(np.diff(means)) / abs(means[-1]), "o-", label="64-particle tablet, τcos = 8 µs")
    ax.set_title("(c) mean axial stress of a fast compression", fontsize=10)
    ax.set_ylabel("|σ̄(Δt) − σ̄(Δt/2)| / σ̄")

    for ax in axes:
        lo, hi = ax.get_ylim()
        x = np.array([dts[-2], dts[0]])
        y0 = math.sqrt(lo * hi)
        for order, style in ((1, ":"), (2, "--")):
            ax.loglog(x, y0 * (x / x[0]) ** order, "k" + style, lw=0.8, label=f"slope {order}")
        ax.axvline(PAPER_DT, color="0.6", lw=0.8)
        ax.set_xlabel("Δt [µs] (grey: the paper's 5e-6)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    out = ROOT / "doc/figures/convergence.png"
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
