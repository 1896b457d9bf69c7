#include "ContactTable.hpp"

#include "HealMat.hpp"
#include "Ip2_HealMat_HealMat_HealPhys.hpp"
#include "Law2_ScGeom_HealPhys_Luding.hpp"
#include "ScGeom.hpp"
#include "../core/Scene.hpp"

namespace healdem {

Real storedNormalEnergy(Real delta, Real deltaMax, const HealPhys& p, Real kc) {
    const Real kStar = p.k1 + p.plasticSlope * deltaMax;
    const Real delta0 = p.plasticSlope * deltaMax * deltaMax / kStar;
    const Real cross = kStar * delta0 / (kStar + kc);
    if (delta <= cross) return -kc * delta * delta / 2;
    return -kc * cross * cross / 2 + kStar * ((delta - delta0) * (delta - delta0) - (cross - delta0) * (cross - delta0)) / 2;
}

namespace {

ContactRow row(std::int32_t i, std::int32_t j, const ScGeom& g, const HealPhys& p, Real kc, Real dt, HealHistory h) {
    LudingForce f;
    Law2_ScGeom_HealPhys_Luding::go<AllEffects>(g, p, kc, dt, h, f);
    return ContactRow{i, j, g.normal, g.delta, g.deltaDot, h.deltaMax, kc, f.fHys, f.fn, f.ft,
                      static_cast<int>(f.branch), f.slip, storedNormalEnergy(g.delta, h.deltaMax, p, kc),
                      p.kt * h.xi.squaredNorm() / 2};
}

}  // namespace

std::vector<ContactRow> contactTable(const Scene& s) {
    const Particles& p = s.particles;
    const ContactStore& c = s.contacts;
    std::vector<ContactRow> rows;
    for (std::size_t k = 0; k < c.size(); ++k) {
        const Pair& pr = c.pairs[k];
        Vector3r rij = p.pos[pr.i] - p.pos[pr.j];
        if (s.cell.enabled)
            for (int a = 0; a < 3; ++a) rij[a] += c.shift[k].s[a] * s.cell.size[a];
        const Real sumR = p.radius[pr.i] + p.radius[pr.j];
        ScGeom g{};
        if (!(rij.squaredNorm() < sumR * sumR) ||
            !Ig2_Sphere_Sphere_ScGeom::go(rij, p.radius[pr.i], p.radius[pr.j], p.vel[pr.i], p.vel[pr.j], p.angVel[pr.i],
                                          p.angVel[pr.j], g))
            continue;
        // The loop's constants: the material pair mixed once (a12 = 1), then scaled to the contact.
        const HealPhys phys = scaleToContact(
            Ip2_HealMat_HealMat_HealPhys::go(healMat(s, p.material[pr.i]), healMat(s, p.material[pr.j]), 1),
            contactSize(p.radius[pr.i], p.radius[pr.j]));
        HealHistory h;
        h.deltaMax = c.deltaMax[k];
        if (c.tangential) h.xi = c.xi[k];
        rows.push_back(row(pr.i, pr.j, g, phys, contactKc(p.kc[pr.i], p.kc[pr.j]), s.dt, h));
    }
    for (std::size_t w = 0; w < s.walls.size(); ++w) {
        const Wall& wall = s.walls[w];
        const WallContacts& wc = s.wallContacts[w];
        for (std::size_t i = 0; i < p.size(); ++i) {
            const Real inside = (p.pos[i][wall.axis] - wall.position) * wall.inwardSign();
            if (!(inside - p.radius[i] < 0)) continue;
            ScGeom g{};
            Ig2_Wall_Sphere_ScGeom::go(wall, p.pos[i], p.radius[i], p.vel[i], p.angVel[i], g);
            const HealPhys phys =
                scaleToContact(Ip2_HealMat_Wall_HealPhys::go(healMat(s, p.material[i]), wall, 1), wallContactSize(p.radius[i]));
            HealHistory h;
            h.deltaMax = wc.deltaMax.size() == p.size() ? wc.deltaMax[i] : 0;  // sized when a run starts
            if (wc.xi.size() == p.size()) h.xi = wc.xi[i];
            rows.push_back(row(static_cast<std::int32_t>(i), -1 - static_cast<std::int32_t>(w), g, phys, wall.kc, s.dt, h));
        }
    }
    return rows;
}

}  // namespace healdem
