"""healdem and YADE side by side: bodies to and from ``O.bodies`` (SI there, mm mg µs here), and a
healdem scene driven live from YADE's engine list.

    import healdem as hd, healdem.yade as hy
    scene = hy.from_yade(O)                  # spheres, walls, materials of O.bodies -> a healdem Scene
    hy.to_yade(scene, O)                     # healdem's state -> O.bodies (viewer, yade.plot, yade.export)
    live = hy.attach(scene, O, steps=200)    # a PyRunner: each O.run() iteration = 200 healdem steps

Correspondence: healdem particle k is the k-th sphere of ``O.bodies`` in id order (erased bodies
skipped); ``to_yade`` creates the spheres (and six wire boxes for the walls) when O.bodies has none.

Materials (``material_from_yade``; YADE in SI, healdem in mm, mg, µs, factors in healdem.units):

    LudingMat (Ip2_LudingMat_LudingMat_LudingPhys)   HealMat
      k1 [N/m]            k1  = k1 / 1e6 [mg/µs²]
      kp [N/m]            k2  = kp / 1e6
      kc [N/m]            kc  = kc / 1e6
      ks [N/m]            kt  = ks / 1e6
      G0 [N s/m]          gamma_n = gamma_t = G0 [mg/µs]   (YADE has one viscosity for both)
      PhiF [-]            phi_f = PhiF
      frictionAngle [rad] mu  = tan(frictionAngle)
      density [kg/m³]     density = density / 1e3 [mg/mm³]
    FrictMat (Ip2_FrictMat_FrictMat_FrictPhys: kn = E a for equal spheres, ks = poisson kn)
      a near-linear spring: k2 = young a_mean / 1e6, k1 = 0.99 k2, phi_f = 1e-4 (so δ* = 0.01 a12:
      loading stiffness within 1 % of k2), kt = poisson k2, kc = 0, gamma_n = gamma_t = 0,
      mu = tan(frictionAngle), density as above (a_mean: the mean radius of that material's spheres).

Walls: YADE ``Wall`` bodies (utils.wall), thin ``Box`` bodies (utils.box, aabbWalls) and ``Facet``
bodies (utils.facetBox) that lie in an axis-aligned plane become healdem's six walls (set_box):
all six faces must be found, or none (then the scene has no walls, or a periodic cell if
O.periodic with a diagonal cell). Any other shape (clumps, cylinders, polyhedra, ...),
non-dynamic spheres, a sheared cell or another material type is refused with a message naming
the body.

A wall's constants are those YADE's Ip2 gives its contacts with the spheres: friction
mu = tan(min(frictionAngle of the sphere material, of the wall's)) (Ip2_LudingMat_LudingMat_
LudingPhys and Ip2_FrictMat_FrictMat_FrictPhys alike), adhesion kc = YADE's ``reduced(kc_sphere,
kc_wall)`` = 2 / (1/kc_sphere + 1/kc_wall), a term dropped for a zero kc (so 2 kc_wall for a sphere
kc of 0: YADE's formula, not healdem's harmonic mean), when both are LudingMat, else 0. healdem's
wall has one mu and kc for all particles: spheres of materials that give different values are
refused. YADE never uses that kc on a wall: a wall has no radius, so Ip2 sets δ* = PhiF 2 a·0/(a+0)
kp/(kp-k1) = 0 and Law2_ScGeom_LudingPhys_Basic runs the contact as a linear spring of the mixed
kp (no plasticity, no adhesion), where healdem's wall contact follows the paper's law with
a12 = 2a, the particle's k1, k2, kt, φf and γ (YADE mixes the wall material's into them too).

Overlaps: a sphere may overlap a wall (either side alike) by up to δ* = k2/(k2-k1) φf 2a of its
healdem material, what healdem itself accepts of a virgin sphere-wall contact in a configuration
placed by hand; deeper ones are refused naming the sphere and the wall, unless
``adopt_overlaps=True``, which accepts any overlap with the centre inside the box and gives the
engine list InteractionLoop(adopt_overlaps=True) (such contacts start loaded to min(δ, δ*), and so
do particle pairs deeper than their δ*, which a run refuses otherwise).

What ``to_yade`` writes (SI): ``b.state.pos`` [m], ``b.shape.radius`` [m], ``b.state.vel`` [m/s]
(healdem's leapfrog half-step velocity), ``b.state.angVel`` [1/s], ``b.shape.color`` (HEALED_COLOR
for a healed particle, else INTACT_COLOR), and two plain Python attributes of the body:
``b.kc`` (the particle's current adhesion kc [N/m]) and ``b.healed`` (0 or 1), readable by
yade.export.VTKExporter(what={'kc': 'b.kc', 'healed': 'b.healed'}) and yade.plot (these two are
not kept by O.save). Wall bodies follow the healdem walls (YADE boxes only).
"""
from __future__ import annotations

import math

import numpy as np

from . import _healdem as hd
from . import parameters, units

__all__ = ["from_yade", "to_yade", "attach", "material_from_yade", "Live", "HEALED_COLOR", "INTACT_COLOR"]

HEALED_COLOR = (0.9, 0.15, 0.1)   # red: kc = kSH
INTACT_COLOR = (0.55, 0.65, 0.85)  # grey-blue
WALL_SHAPES = ("Wall", "Box", "Facet")
FRICTMAT_K1_RATIO = 0.99
FRICTMAT_PHI_F = 1e-4


def _bodies(O):
    return [b for b in O.bodies if b is not None]


def _shape(b):
    return type(b.shape).__name__ if b.shape is not None else "None"


def spheres_of(O):
    """The sphere bodies of O.bodies in id order (healdem particle k <-> k-th sphere)."""
    return [b for b in _bodies(O) if _shape(b) == "Sphere"]


def _healmat(kind, **fields) -> hd.HealMat:
    """A HealMat from a mapping that names every one of its fields (its field table, the one
    registration): a field added to HealMat without a YADE mapping fails here, loudly, instead of
    keeping its C++ default in every import unnoticed."""
    missing = [n for n in parameters.names("HealMat") if n not in fields]
    if missing:
        raise NotImplementedError(f"healdem.yade maps no YADE {kind} value to HealMat's {missing}: add them to "
                                  "material_from_yade (and to this module's doc table)")
    return hd.HealMat(**fields)


def material_from_yade(mat, radius_mean: float | None = None) -> hd.HealMat:
    """A HealMat for YADE material ``mat`` (SI), following the table of this module's doc.
    ``radius_mean`` [m]: the mean radius of its spheres, needed for a FrictMat."""
    kind = type(mat).__name__
    mu = math.tan(mat.frictionAngle)
    rho = units.from_si(mat.density, "density")
    if kind == "LudingMat":
        k = lambda v: units.from_si(v, "stiffness")  # noqa: E731
        for name in ("k1", "kp", "kc", "ks", "G0", "PhiF", "frictionAngle", "density"):
            v = getattr(mat, name)
            if not math.isfinite(v):
                raise ValueError(f"LudingMat {mat.label or mat.id}: {name} = {v} is invalid: must be set (finite)")
        if not 0 < mat.k1 < mat.kp:
            raise ValueError(f"LudingMat {mat.label or mat.id}: k1 = {mat.k1} N/m is invalid: must be 0 < k1 < kp = "
                             f"{mat.kp} N/m")
        g = units.from_si(mat.G0, "viscosity")
        return _healmat(kind, density=rho, k1=k(mat.k1), k2=k(mat.kp), kc=k(mat.kc), kt=k(mat.ks), mu=mu,
                        gamma_n=g, gamma_t=g, phi_f=mat.PhiF)
    if kind == "FrictMat":
        if radius_mean is None or not radius_mean > 0:
            raise ValueError(f"FrictMat {mat.label or mat.id}: radius_mean = {radius_mean} is invalid: give the mean "
                             "radius [m] of its spheres (kn = young x radius)")
        k2 = units.from_si(mat.young * radius_mean, "stiffness")
        return _healmat(kind, density=rho, k1=FRICTMAT_K1_RATIO * k2, k2=k2, kc=0.0, kt=mat.poisson * k2, mu=mu,
                        gamma_n=0.0, gamma_t=0.0, phi_f=FRICTMAT_PHI_F)
    raise TypeError(f"material {mat.label or mat.id} is a YADE {kind}: from_yade maps LudingMat and FrictMat only "
                    "(see healdem.yade's doc for the mapping)")


def _plane(b, centre):
    """(axis, side, coordinate [m]) of a wall-like body, side -1 for a wall below the spheres."""
    shape = _shape(b)
    pos = np.asarray(b.state.pos)
    if shape == "Wall":
        axis = int(b.shape.axis)
        coord = pos[axis]
    elif shape == "Box":
        ext = np.asarray(b.shape.extents)
        axis = int(np.argmin(ext))
        if ext[axis] > 0.5 * np.sort(ext)[1]:
            raise ValueError(f"body {b.id} is a Box of extents {tuple(ext)} m: not a thin wall (its thinnest edge must "
                             "be under half the next)")
        if not np.allclose(np.abs(np.asarray(b.state.ori.toRotationMatrix())), np.eye(3), atol=1e-9):
            raise ValueError(f"body {b.id} is a rotated Box: from_yade takes axis-aligned walls only")
        inner = 1 if centre[axis] > pos[axis] else -1
        coord = pos[axis] + inner * ext[axis]
    else:  # Facet
        verts = np.array([np.asarray(b.state.pos + b.state.ori * v) for v in b.shape.vertices])
        spread = np.ptp(verts, axis=0)
        axis = int(np.argmin(spread))
        if spread[axis] > 1e-9 * max(np.abs(verts).max(), 1e-30):
            raise ValueError(f"body {b.id} is a Facet not in an axis-aligned plane (vertices {verts.tolist()} m)")
        coord = float(verts[:, axis].mean())
    side = -1 if centre[axis] > coord else 1
    return axis, side, float(coord)


def from_yade(O, engines: bool = True, gamma_b: float = 0.0, gamma_br: float = 0.0, use_yade_dt: bool = False,
              adopt_overlaps: bool = False):
    """A healdem Scene (mm, mg, µs) from YADE's O.bodies (SI): spheres with positions, radii,
    velocities and angular velocities, materials and walls mapped as this module's doc says.

    ``engines``: give the scene the standard engine list (ForceResetter, Collider,
    InteractionLoop, BackgroundDamping if ``gamma_b`` or ``gamma_br`` > 0 [mg/µs], WallController
    with walls, NewtonIntegrator). ``use_yade_dt``: take O.dt [s] as the time step (else healdem's
    recommendation, scene.time_step()). ``adopt_overlaps``: accept spheres overlapping a wall
    by more than δ* and give the InteractionLoop adopt_overlaps=True (the module doc). Refuses
    what healdem cannot represent, naming the body.
    """
    bodies = _bodies(O)
    spheres, walls = [], []
    for b in bodies:
        shape = _shape(b)
        if b.isClump or b.isClumpMember:
            raise TypeError(f"body {b.id} belongs to a clump: healdem has spheres only")
        if shape == "Sphere":
            if not b.dynamic:
                raise ValueError(f"body {b.id} is a non-dynamic sphere: healdem moves every sphere (fix walls instead)")
            spheres.append(b)
        elif shape in WALL_SHAPES:
            walls.append(b)
        else:
            raise TypeError(f"body {b.id} has a YADE {shape} shape: from_yade takes spheres and axis-aligned "
                            f"{'/'.join(WALL_SHAPES)} walls only")
    if not spheres:
        raise ValueError("O.bodies holds no spheres: nothing for a healdem scene")
    pos = np.array([tuple(b.state.pos) for b in spheres])
    radius = np.array([b.shape.radius for b in spheres])
    scene = hd.Scene()
    groups = {}
    for k, b in enumerate(spheres):
        groups.setdefault(b.material.id if b.material.id >= 0 else repr(b.material.dict()), []).append(k)
    order = np.empty(len(spheres), dtype=int)
    start = 0
    for key, members in groups.items():
        mat = material_from_yade(spheres[members[0]].material, float(radius[members].mean()))
        m = scene.add_material(mat)
        idx = np.array(members)
        vel = np.array([tuple(spheres[k].state.vel) for k in idx])
        scene.add_spheres(units.from_si(pos[idx], "length"), units.from_si(radius[idx], "length"), m,
                          units.from_si(vel, "velocity"))
        order[start:start + len(idx)] = idx
        start += len(idx)
    if not np.array_equal(order, np.arange(len(spheres))):
        raise ValueError("from_yade: spheres of different materials are interleaved in O.bodies; healdem keeps "
                         "particle k = k-th sphere, so give each material's spheres consecutive ids")
    scene.angvel[:] = units.from_si(np.array([tuple(b.state.angVel) for b in spheres]), "angular_velocity")
    _walls_from_yade(scene, O, walls, spheres, pos, radius, adopt_overlaps)
    if use_yade_dt:
        scene.dt = units.from_si(O.dt, "time")
    if engines:
        scene.engines = default_engines(scene, gamma_b, gamma_br, adopt_overlaps)
    return scene


def yade_reduced(a: float, b: float) -> float:
    """YADE's Ip2_LudingMat_LudingMat_LudingPhys::reduced(a, b): 2 / (1/a + 1/b), a zero term
    dropped (so 2 b when a is 0), 0 when both are 0; computed in YADE's order of operations."""
    r = (1 / a if a else 0.0) + (1 / b if b else 0.0)
    r = 1 / r if r else 0.0
    return 2.0 * r


def _wall_constants(b, sphere_mats):
    """(mu, kc [N/m]) YADE's Ip2 gives the contacts of wall body ``b`` with spheres of
    ``sphere_mats``; refused if those materials give different values (healdem's wall has one)."""
    wm = b.material
    values = {}
    for m in sphere_mats:
        if hasattr(wm, "frictionAngle") and hasattr(m, "frictionAngle"):
            mu = math.tan(min(m.frictionAngle, wm.frictionAngle))
        else:
            mu = 0.0
        luding = type(wm).__name__ == "LudingMat" and type(m).__name__ == "LudingMat"
        kc = yade_reduced(m.kc, wm.kc) if luding else 0.0
        values.setdefault((mu, kc), []).append(m.label or str(m.id))
    if len(values) > 1:
        found = "; ".join(f"mu = {mu:.6g}, kc = {kc:.6g} N/m with material {', '.join(names)}"
                          for (mu, kc), names in values.items())
        raise ValueError(f"body {b.id} (a wall): YADE's Ip2 gives its contacts different constants with the spheres' "
                         f"materials ({found}); a healdem wall has one mu and kc for every particle: give the spheres "
                         "materials of one friction angle and kc, or import without walls")
    return next(iter(values))


def _walls_from_yade(scene, O, walls, spheres, pos, radius, adopt_overlaps=False):
    centre = pos.mean(axis=0)
    planes = {}
    for b in walls:
        axis, side, coord = _plane(b, centre)
        if (axis, side) in planes and not math.isclose(planes[(axis, side)][0], coord, rel_tol=1e-9, abs_tol=1e-15):
            raise ValueError(f"body {b.id}: a second '{'xyz'[axis]}{'-+'[side > 0]}' wall at {coord} m (another is at "
                             f"{planes[(axis, side)][0]} m): healdem has one wall per face")
        planes.setdefault((axis, side), (coord, b))
    if O.periodic:
        if planes:
            raise ValueError("O.periodic with walls: healdem has either a periodic cell or walls")
        h = np.asarray(O.cell.hSize)
        if not np.allclose(h, np.diag(np.diag(h)), atol=1e-12 * np.abs(h).max()):
            raise ValueError(f"O.cell.hSize = {h.tolist()} m is sheared: healdem's periodic cell is a box")
        scene.set_periodic(units.from_si(np.diag(h), "length").tolist())
        return
    if not planes:
        return
    missing = [f"{'xyz'[a]}{'-+'[s > 0]}" for a in range(3) for s in (-1, 1) if (a, s) not in planes]
    if missing:
        raise ValueError(f"walls found on {len(planes)} faces, missing {', '.join(missing)}: healdem's walls are the six "
                         "faces of a box (set_box); give all six or none")
    lo = np.array([planes[(a, -1)][0] for a in range(3)])
    hi = np.array([planes[(a, 1)][0] for a in range(3)])
    # What healdem accepts of a virgin sphere-wall overlap placed by hand (InteractionLoop's check):
    # delta* = k2/(k2 - k1) phi_f a12 with a12 = 2a (a wall is a sphere of infinite radius), the
    # particle's material; both sides alike.
    mats = scene.materials
    ratio = np.array([mats[m].k2 / (mats[m].k2 - mats[m].k1) * mats[m].phi_f * 2 for m in range(len(mats))])
    dstar = ratio[np.asarray(scene.material)] * radius
    for a in range(3):
        for side, gap in ((-1, pos[:, a] - lo[a]), (1, hi[a] - pos[:, a])):
            name = f"{'xyz'[a]}{'-+'[side > 0]}"
            delta = radius - gap
            beyond = np.flatnonzero(gap <= 0)
            if beyond.size:
                k = int(beyond[0])
                raise ValueError(f"sphere {k} (body {spheres[k].id}, centre {pos[k].tolist()} m) has its centre on or "
                                 f"beyond wall {name} at {planes[(a, side)][0]} m: outside the box [{lo.tolist()}, "
                                 f"{hi.tolist()}] m")
            deep = np.flatnonzero(delta > dstar * (1 + 1e-12)) if not adopt_overlaps else np.array([], dtype=int)
            if deep.size:
                k = int(deep[np.argmax((delta / dstar)[deep])])
                raise ValueError(f"sphere {k} (body {spheres[k].id}, centre {pos[k].tolist()} m, radius {radius[k]} m) "
                                 f"overlaps wall {name} by {delta[k]:.6g} m > delta* = {dstar[k]:.6g} m (k2/(k2-k1) "
                                 "phi_f 2a), more than healdem accepts of a contact without history: move it inside, "
                                 "or from_yade(..., adopt_overlaps=True) to start it loaded to delta*")
    scene.set_box(units.from_si(lo, "length").tolist(), units.from_si(hi, "length").tolist())
    sphere_mats = list({(b.material.id if b.material.id >= 0 else repr(b.material.dict())): b.material
                        for b in spheres}.values())
    for wall in scene.walls:
        b = planes[(wall.axis, wall.side)][1]
        if _shape(b) == "Box":
            b.healdem_wall = (wall.axis, wall.side)  # to_yade moves this box with the wall
        mu, kc = _wall_constants(b, sphere_mats)
        wall.mu = mu
        wall.kc = units.from_si(kc, "stiffness")


def default_engines(scene, gamma_b: float = 0.0, gamma_br: float = 0.0, adopt_overlaps: bool = False):
    """The standard engine list for ``scene`` (walls: WallController; ``adopt_overlaps``: the
    InteractionLoop's)."""
    engines = [hd.ForceResetter(), hd.Collider(), hd.InteractionLoop(adopt_overlaps=adopt_overlaps)]
    if gamma_b > 0 or gamma_br > 0:
        engines.append(hd.BackgroundDamping(gamma_b=gamma_b, gamma_br=gamma_br))
    if scene.walls:
        engines.append(hd.WallController())
    return engines + [hd.NewtonIntegrator()]


def _wall_boxes(O):
    """{(axis, side): YADE Box body} of the wire boxes to_yade made (or any thin boxes)."""
    out = {}
    for b in _bodies(O):
        if _shape(b) == "Box" and getattr(b, "healdem_wall", None):
            out[tuple(b.healdem_wall)] = b
    return out


def _wall_box_geometry(scene, wall):
    lo = np.array([scene.wall(f"{a}-").position for a in "xyz"])
    hi = np.array([scene.wall(f"{a}+").position for a in "xyz"])
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    thick = 0.02 * half.min()
    centre[wall.axis] = wall.position + wall.side * thick
    half[wall.axis] = thick
    return units.to_si(centre, "length"), units.to_si(half, "length")


def to_yade(scene, O, colors: bool = True):
    """Write healdem's state into O.bodies (SI; what is written: this module's doc). Creates the
    spheres (and wire boxes for the walls) when O.bodies holds no sphere; otherwise O.bodies must
    hold exactly scene.n spheres. Returns the list of sphere bodies."""
    from yade import Vector3, utils  # only inside YADE

    spheres = spheres_of(O)
    pos = units.to_si(np.asarray(scene.pos), "length")
    radius = units.to_si(np.asarray(scene.radius), "length")
    if not spheres:
        ids = O.bodies.append([utils.sphere(tuple(p), float(r)) for p, r in zip(pos, radius)])
        spheres = [O.bodies[i] for i in ids]
        for wall in scene.walls:
            c, h = _wall_box_geometry(scene, wall)
            b = utils.box(tuple(c), tuple(h), fixed=True, wire=True, color=(0.3, 0.3, 0.3))
            O.bodies.append(b)
            b.healdem_wall = (wall.axis, wall.side)
    if len(spheres) != scene.n:
        raise ValueError(f"O.bodies holds {len(spheres)} spheres, the healdem scene {scene.n}: to_yade pairs particle k "
                         "with the k-th sphere (or creates them in an O.bodies without spheres)")
    vel = units.to_si(np.asarray(scene.vel), "velocity")
    angvel = units.to_si(np.asarray(scene.angvel), "angular_velocity")
    kc = units.to_si(np.asarray(scene.kc), "stiffness")
    healed = np.asarray(scene.healed)
    for k, b in enumerate(spheres):
        b.state.pos = Vector3(*pos[k])
        b.shape.radius = float(radius[k])
        b.state.vel = Vector3(*vel[k])
        b.state.angVel = Vector3(*angvel[k])
        b.kc = float(kc[k])
        b.healed = int(healed[k])
        if colors:
            b.shape.color = HEALED_COLOR if healed[k] else INTACT_COLOR
    boxes = _wall_boxes(O)
    for wall in scene.walls:
        b = boxes.get((wall.axis, wall.side))
        if b is not None:
            c, h = _wall_box_geometry(scene, wall)
            b.state.pos = Vector3(*c)
            b.shape.extents = Vector3(*h)
    return spheres


_LIVE = {}


class Live:
    """A healdem scene run by a YADE PyRunner (made by :func:`attach`): each call runs
    ``steps`` healdem steps, mirrors the state into O.bodies (to_yade), calls ``record`` (a
    callable without arguments returning a dict, given to yade.plot.addData) and pauses YADE
    (O.pause()) once ``until()`` is True. ``O.time`` follows healdem's time in seconds."""

    def __init__(self, scene, O, steps, until=None, record=None, label="healdem"):
        self.scene, self.O, self.steps, self.until, self.record, self.label = scene, O, steps, until, record, label
        self.calls = 0

    def __call__(self):
        self.scene.run(self.steps)
        to_yade(self.scene, self.O)
        self.calls += 1
        self.O.dt = units.to_si(self.steps * self.scene.dt, "time")
        if self.record is not None:
            from yade import plot

            plot.addData(**self.record())
        if self.until is not None and self.until():
            self.O.pause()

    def detach(self):
        """Take the PyRunner out of O.engines."""
        self.O.engines = [e for e in self.O.engines if getattr(e, "label", None) != self.label]
        _LIVE.pop(self.label, None)


def attach(scene, O, steps: int = 100, until=None, record=None, label: str = "healdem", replace: bool = True):
    """Put a PyRunner into O.engines that advances ``scene`` by ``steps`` healdem steps per YADE
    iteration and mirrors it into O.bodies, so O.run(), yade.qt and yade.plot follow it;
    O.pause() pauses it. ``replace``: O.engines becomes that PyRunner alone (YADE's own engines
    would move the same bodies); False appends it. Returns the :class:`Live` object."""
    from yade import PyRunner

    if int(steps) != steps or steps < 1:
        raise ValueError(f"steps = {steps} is invalid: must be an integer >= 1 (healdem steps per YADE iteration)")
    if not label.isidentifier():
        raise ValueError(f"label = {label!r} is invalid: must be a Python identifier")
    if scene.dt <= 0:
        raise ValueError("scene.dt is not set: add the spheres first")
    live = Live(scene, O, int(steps), until, record, label)
    _LIVE[label] = live
    to_yade(scene, O)
    O.dt = units.to_si(steps * scene.dt, "time")
    runner = PyRunner(command=f"__import__('healdem.yade').yade._LIVE[{label!r}]()", iterPeriod=1, initRun=True, label=label)
    O.engines = [runner] if replace else list(O.engines) + [runner]
    return live


def _foreign(engines):
    """Index and name of the first healdem engine in a list meant for YADE's O.engines, or None."""
    for k, e in enumerate(engines):
        if isinstance(e, hd.Engine):
            return k, type(e).__name__
    return None


def guard_yade_engines():
    """Make ``O.engines = [...]`` with a healdem engine in it fail with a message saying where it
    belongs (YADE's own error is a bare converter TypeError). Installed by ``import healdem``
    inside YADE; wraps the setter of yade.wrapper.Omega.engines, nothing else changes."""
    import yade.wrapper

    prop = yade.wrapper.Omega.__dict__.get("engines")
    if not isinstance(prop, property) or getattr(prop.fset, "_healdem_guard", False):
        return

    def setter(self, engines):
        engines = list(engines)
        bad = _foreign(engines)
        if bad is not None:
            raise TypeError(f"O.engines: item {bad[0]} is a healdem.{bad[1]}, a healdem engine: it belongs in a healdem "
                            f"scene's scene.engines, not in YADE's O.engines (YADE's own is yade.{bad[1]} where it "
                            "exists); to run a healdem scene from YADE use healdem.yade.attach(scene, O)")
        prop.fset(self, engines)

    setter._healdem_guard = True
    yade.wrapper.Omega.engines = property(prop.fget, setter, prop.fdel, prop.__doc__)
