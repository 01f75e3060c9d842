#include "volclip/io/ReadLimits.h"

#include "volclip/core/Error.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>

namespace volclip::io {

namespace {

struct ProcessLimits {
    std::mutex mutex;
    ReadLimits limits = fromEnvironment();

    static ReadLimits fromEnvironment()
    {
        ReadLimits limits;
        if (const char* value = std::getenv(kMaxMemoryVariable))
            if (const auto bytes = parseMemorySize(value)) limits.maxDecodedBytes = *bytes;
        return limits;
    }
};

ProcessLimits& processLimits()
{
    static ProcessLimits process;
    return process;
}

thread_local std::optional<ReadLimits> threadLimits;

} // namespace

ReadLimits readLimits()
{
    if (threadLimits) return *threadLimits;
    ProcessLimits& process = processLimits();
    const std::lock_guard<std::mutex> lock(process.mutex);
    return process.limits;
}

void setReadLimits(const ReadLimits& limits)
{
    ProcessLimits& process = processLimits();
    const std::lock_guard<std::mutex> lock(process.mutex);
    process.limits = limits;
}

ScopedReadLimits::ScopedReadLimits(const ReadLimits& limits) : previous_(threadLimits)
{
    threadLimits = limits;
}

ScopedReadLimits::~ScopedReadLimits()
{
    threadLimits = previous_;
}

std::optional<std::uint64_t> parseMemorySize(std::string_view text)
{
    while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front())))
        text.remove_prefix(1);
    while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back())))
        text.remove_suffix(1);
    double number = 0.0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), number);
    if (error != std::errc() || end == text.data()) return std::nullopt;
    std::string unit(end, text.data() + text.size());
    while (!unit.empty() && std::isspace(static_cast<unsigned char>(unit.front())))
        unit.erase(unit.begin());
    for (char& c : unit) c = char(std::toupper(static_cast<unsigned char>(c)));
    if (unit.size() >= 2 && unit.substr(unit.size() - 2) == "IB")
        unit.resize(unit.size() - 2);
    else if (!unit.empty() && unit.back() == 'B')
        unit.pop_back();
    double scale = 1.0;
    if (unit == "K")
        scale = 1024.0;
    else if (unit == "M")
        scale = 1024.0 * 1024.0;
    else if (unit == "G")
        scale = 1024.0 * 1024.0 * 1024.0;
    else if (unit == "T")
        scale = 1024.0 * 1024.0 * 1024.0 * 1024.0;
    else if (!unit.empty())
        return std::nullopt;
    const double bytes = std::floor(number * scale);
    // Below 2^63: a size any allocation check can compare with.
    if (!(bytes >= 1.0) || !(bytes < 9.2e18)) return std::nullopt;
    return std::uint64_t(bytes);
}

std::string memorySizeText(std::uint64_t bytes)
{
    const double kib = 1024.0, mib = kib * 1024.0, gib = mib * 1024.0;
    char text[64];
    if (bytes >= std::uint64_t(gib))
        std::snprintf(text, sizeof text, "%.1f GiB", double(bytes) / gib);
    else if (bytes >= std::uint64_t(mib))
        std::snprintf(text, sizeof text, "%.1f MiB", double(bytes) / mib);
    else if (bytes >= std::uint64_t(kib))
        std::snprintf(text, sizeof text, "%.1f KiB", double(bytes) / kib);
    else
        std::snprintf(text, sizeof text, "%llu bytes", static_cast<unsigned long long>(bytes));
    return text;
}

void checkMaxMemoryVariable()
{
    const char* value = std::getenv(kMaxMemoryVariable);
    if (value && !parseMemorySize(value))
        throw Error(std::string(kMaxMemoryVariable) + ": '" + value +
                    "' is not a memory size (examples: 2G, 512M, 1.5GiB, 1073741824)");
}

} // namespace volclip::io
