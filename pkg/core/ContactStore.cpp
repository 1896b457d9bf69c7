#include "ContactStore.hpp"

namespace healdem {

void ContactStore::merge(std::vector<Pair> fresh, std::vector<ImageShift> freshShift) {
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
    shift = std::move(freshShift);
    deltaMax = std::move(dm);
    xi = std::move(x);
    if (!snapshot.empty()) snapshot.assign(pairs.size(), NormalSnapshot{0, 0, 0});  // asked for: keep it sized
    ++version;
}

std::size_t ContactStore::touching() const {
    std::size_t n = 0;
    for (Real d : deltaMax) n += d > 0;
    return n;
}

}  // namespace healdem
