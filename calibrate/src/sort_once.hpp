// Internal to calibrate_lib: a stable sort that moves each element once.
#pragma once

#include <algorithm>
#include <cstddef>
#include <numeric>
#include <utility>
#include <vector>

namespace calibrate {

/// Sorts `v` stably by `less`, through a vector of indices, then moves each element into place
/// once. std::stable_sort on the Solutions themselves (Eigen vectors in std::optional) made GCC 12
/// warn of uninitialised reads that do not happen (-Wmaybe-uninitialized).
///
///     stable_sort_moving_once(found, [](const Solution& a, const Solution& b) { return a.sensitivity < b.sensitivity; });
template <class T, class Less>
void stable_sort_moving_once(std::vector<T>& v, Less less) {
    std::vector<std::size_t> order(v.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return less(v[a], v[b]); });
    std::vector<T> sorted;
    sorted.reserve(v.size());
    for (std::size_t i : order) sorted.push_back(std::move(v[i]));
    v = std::move(sorted);
}

}  // namespace calibrate
