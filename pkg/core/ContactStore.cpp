#include "ContactStore.hpp"

namespace healdem {

void ContactStore::merge(std::vector<Pair> fresh) {
    std::vector<Real> dm(fresh.size(), 0);
    std::vector<Vector3r> x(tangential ? fresh.size() : 0, Vector3r::Zero());
    std::size_t o = 0;
    for (std::size_t n = 0; n < fresh.size() && o < pairs.size(); ++n) {
        while (o < pairs.size() && pairs[o] < fresh[n]) ++o;
        if (o < pairs.size() && pairs[o].samePair(fresh[n])) {
            dm[n] = deltaMax[o];
            if (tangential) x[n] = xi[o];
        }
    }
    pairs = std::move(fresh);
    deltaMax = std::move(dm);
    xi = std::move(x);
    ++version;
}

void ContactStore::buildAdjacency(std::size_t nParticles) {
    adjStart.assign(nParticles + 1, 0);
    for (const Pair& p : pairs) {
        ++adjStart[p.i + 1];
        ++adjStart[p.j + 1];
    }
    for (std::size_t k = 0; k < nParticles; ++k) adjStart[k + 1] += adjStart[k];
    adjPair.resize(2 * pairs.size());
    std::vector<std::int32_t> fill(adjStart.begin(), adjStart.end() - 1);
    for (std::size_t k = 0; k < pairs.size(); ++k) {
        adjPair[fill[pairs[k].i]++] = static_cast<std::int32_t>(2 * k);      // particle is i
        adjPair[fill[pairs[k].j]++] = static_cast<std::int32_t>(2 * k + 1);  // particle is j
    }
}

std::size_t ContactStore::touching() const {
    std::size_t n = 0;
    for (Real d : deltaMax) n += d > 0;
    return n;
}

}  // namespace healdem
