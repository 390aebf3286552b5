// Independent tasks on a few threads, for the diagnosis's simulations and the benchmark's cases.
// Internal to diagnose.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

namespace diagnose::detail {

/// `jobs`, or one per core where it is 0 or less.
inline int jobs_or_cores(int jobs) { return jobs > 0 ? jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

/// task(i) for every i in [0, n), on up to jobs_or_cores(jobs) threads (the caller's among them),
/// each taking the next index as it is free. Each task must write only what index i owns. After
/// every thread has joined, the first error in index order is rethrown. Returns the threads used.
///
///     std::vector<double> out(8);
///     side_by_side(out.size(), 2, [&](std::size_t i) { out[i] = std::sqrt(double(i)); });
template <class Task>
int side_by_side(std::size_t n, int jobs, Task&& task) {
    std::vector<std::exception_ptr> errors(n);
    std::atomic<std::size_t> next{0};
    auto work = [&] {
        for (std::size_t i; (i = next++) < n;) {
            try {
                task(i);
            } catch (...) {
                errors[i] = std::current_exception();
            }
        }
    };
    const std::size_t n_threads = std::min(static_cast<std::size_t>(jobs_or_cores(jobs)), n);
    std::vector<std::thread> team;
    for (std::size_t k = 1; k < n_threads; ++k) team.emplace_back(work);
    work();
    for (auto& t : team) t.join();
    for (const auto& e : errors)
        if (e) std::rethrow_exception(e);
    return static_cast<int>(std::max<std::size_t>(n_threads, 1));
}

}  // namespace diagnose::detail
