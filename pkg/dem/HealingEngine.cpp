#include "HealingEngine.hpp"

#include <algorithm>
#include <cmath>

#include "../core/FieldState.hpp"
#include "Ip2_HealMat_HealMat_HealPhys.hpp"

namespace healdem {

void HealingEngine::declare(const Scene&, Effects& fx) const {
    fx.kcReachable = std::max(fx.kcReachable, kSh);
    if (!preemptive) fx.normalViscosity = true;
}

long HealingEngine::interval(const Scene& scene) const {
    if (tauD == 0) return 1;
    const Real k = std::ceil(tauD / scene.dt * (1 - 1e-12));  // τD an exact multiple of Δt: that multiple
    return k < 1 ? 1 : static_cast<long>(std::min<Real>(k, 1e18));
}

void HealingEngine::start(Scene& scene) {
    validate();
    Particles& p = scene.particles;
    if (preemptive) {
        for (std::size_t i = 0; i < p.size(); ++i) {
            p.kc[i] = kSh;
            p.healed[i] = 1;
        }
        request(scene, false);
        return;
    }
    // The first sweep falls on the first step of the first run.
    request(scene, sinceSweep < 0 || sinceSweep + 1 >= interval(scene));
    counts_.assign(scene.threads, Count{sinceSweep});
}

void HealingEngine::request(Scene& scene, bool next) {
    ContactStore& c = scene.contacts;
    if (next && c.snapshot.size() != c.size()) c.snapshot.assign(c.size(), NormalSnapshot{0, 0, 0});
    if (!next && !c.snapshot.empty()) c.snapshot = {};
}

void HealingEngine::action(Scene& scene) {
    if (preemptive) return;
    // Every thread decides alike: from its own count and whether the snapshot was asked for,
    // which only serial parts change. A step that neither sweeps nor asks for the next step's
    // snapshot has nothing to do (the snapshot stays empty).
    long& since = counts_[scene.rank()].since;
    const bool due = !scene.contacts.snapshot.empty();
    since = due ? 0 : since + 1;
    const bool next = since + 1 >= interval(scene);
    if (due || next)
        scene.serial([&] {
            if (due) sweep(scene);
            request(scene, next);
        });
    if (scene.rank() == 0) sinceSweep = since;  // read between runs only (a state file, Python)
}

void HealingEngine::sweep(Scene& scene) {
    Particles& p = scene.particles;
    const ContactStore& c = scene.contacts;
    // Detection on the state before the sweep: every criterion with the kc the law used.
    std::vector<std::size_t> found;
    for (std::size_t k = 0; k < c.size(); ++k) {
        const Pair& pr = c.pairs[k];
        if (damaged(c.snapshot[k], contactKc(p.kc[pr.i], p.kc[pr.j]))) found.push_back(k);
    }
    for (std::size_t k : found) {
        const Pair& pr = c.pairs[k];
        ++detections;
        bool healedOne = false;
        for (std::int32_t i : {pr.i, pr.j}) {
            if (p.healed[i]) continue;
            p.healed[i] = 1;
            p.kc[i] = kSh;
            healedOne = true;
        }
        events += healedOne;
    }
}

void HealingEngine::save(StateWriter& w) const { saveFields(w, "healing", *this); }
void HealingEngine::load(StateReader& r) { loadFields(r, "healing", *this); }

HealedFractions healedFractions(const Scene& scene) {
    const Particles& p = scene.particles;
    const ContactStore& c = scene.contacts;
    HealedFractions f;
    std::size_t one = 0, two = 0;
    for (std::size_t k = 0; k < c.size(); ++k) {
        if (!(c.deltaMax[k] > 0)) continue;
        ++f.contacts;
        const int h = p.healed[c.pairs[k].i] + p.healed[c.pairs[k].j];
        one += h >= 1;
        two += h == 2;
    }
    if (f.contacts) {
        f.one = static_cast<Real>(one) / f.contacts;
        f.two = static_cast<Real>(two) / f.contacts;
    }
    return f;
}

}  // namespace healdem
