#pragma once

#include <algorithm>
#include <atomic>
#include <thread>
#include <vector>

namespace volclip {

/// Run body(begin, end) over [0, count) in chunks of `chunk`, handed out on demand to one thread
/// per core, so that uneven work (slabs that cut a surface and slabs that do not) still balances.
/// The body must only write data that no other chunk writes. The project's one parallel loop:
/// the segmentation's distance fields and the reference renderer's rows use it.
template <typename Body>
void parallelForChunks(int count, int chunk, const Body& body)
{
    chunk = std::max(chunk, 1);
    const int chunks = (count + chunk - 1) / chunk;
    const int threads =
        std::clamp(int(std::thread::hardware_concurrency()), 1, std::max(chunks, 1));
    std::atomic<int> next{0};
    auto worker = [&] {
        for (int c = next.fetch_add(1); c < chunks; c = next.fetch_add(1)) {
            body(c * chunk, std::min(count, (c + 1) * chunk));
        }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (auto& thread : pool) thread.join();
}

} // namespace volclip
