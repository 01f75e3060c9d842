#include "volclip/core/Message.h"

#include <algorithm>
#include <cstdio>
#include <mutex>
#include <utility>
#include <vector>

namespace volclip {

namespace {

/// Length of the UTF-8 sequence starting at `text[at]` (RFC 3629: no overlong forms, no
/// surrogates, nothing above U+10FFFF), 0 when the bytes there are not one.
std::size_t utf8Length(std::string_view text, std::size_t at)
{
    const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
    const unsigned char lead = byte(at);
    std::size_t length = 0;
    unsigned char low = 0x80, high = 0xbf; // range of the second byte
    if (lead >= 0xc2 && lead <= 0xdf) {
        length = 2;
    } else if (lead >= 0xe0 && lead <= 0xef) {
        length = 3;
        if (lead == 0xe0) low = 0xa0;
        if (lead == 0xed) high = 0x9f;
    } else if (lead >= 0xf0 && lead <= 0xf4) {
        length = 4;
        if (lead == 0xf0) low = 0x90;
        if (lead == 0xf4) high = 0x8f;
    } else {
        return 0;
    }
    if (at + length > text.size()) return 0;
    if (byte(at + 1) < low || byte(at + 1) > high) return 0;
    for (std::size_t i = 2; i < length; ++i)
        if (byte(at + i) < 0x80 || byte(at + i) > 0xbf) return 0;
    return length;
}

struct HeldWarnings {
    std::mutex mutex;
    bool hold = false;
    std::vector<std::string> messages;
};

void print(const std::string& message)
{
    std::fprintf(stderr, "volclip: warning: %s\n", oneLine(message).c_str());
}

HeldWarnings& heldWarnings()
{
    static HeldWarnings held;
    return held;
}

} // namespace

std::string oneLine(std::string_view message)
{
    return escapedText(message, kMaxMessageChars);
}

std::string escapedText(std::string_view message, std::size_t maxChars)
{
    std::string line;
    line.reserve(std::min(message.size(), maxChars) + 8);
    std::size_t characters = 0;
    std::size_t at = 0;
    while (at < message.size() && characters < maxChars) {
        const auto c = static_cast<unsigned char>(message[at]);
        if (c >= 0x20 && c < 0x7f) {
            line.push_back(char(c));
            ++at;
        } else if (c == '\n') {
            line += "\\n";
            ++at;
        } else if (c == '\t') {
            line += "\\t";
            ++at;
        } else if (c == '\r') {
            line += "\\r";
            ++at;
        } else if (const std::size_t length = c >= 0x80 ? utf8Length(message, at) : 0) {
            // U+0080..U+009F are C1 control characters: escaped like the C0 ones.
            if (length == 2 && c == 0xc2 && static_cast<unsigned char>(message[at + 1]) < 0xa0) {
                char escaped[8];
                std::snprintf(escaped, sizeof escaped, "\\u%04x",
                              unsigned(static_cast<unsigned char>(message[at + 1])));
                line += escaped;
            } else {
                line.append(message.substr(at, length));
            }
            at += length;
        } else {
            char escaped[8];
            std::snprintf(escaped, sizeof escaped, "\\x%02x", unsigned(c));
            line += escaped;
            ++at;
        }
        ++characters;
    }
    if (at < message.size()) line += "...";
    return line;
}

void warn(std::string_view message)
{
    HeldWarnings& held = heldWarnings();
    const std::lock_guard<std::mutex> lock(held.mutex);
    if (held.hold) {
        held.messages.emplace_back(message);
        return;
    }
    print(std::string(message));
    std::fflush(stderr);
}

void holdWarnings(bool hold)
{
    if (!hold) flushWarnings();
    HeldWarnings& held = heldWarnings();
    const std::lock_guard<std::mutex> lock(held.mutex);
    held.hold = hold;
}

void flushWarnings()
{
    HeldWarnings& held = heldWarnings();
    std::vector<std::string> messages;
    {
        const std::lock_guard<std::mutex> lock(held.mutex);
        messages.swap(held.messages);
    }
    for (const std::string& message : messages) print(message);
    std::fflush(stderr);
}

std::vector<std::string> takeHeldWarnings()
{
    HeldWarnings& held = heldWarnings();
    const std::lock_guard<std::mutex> lock(held.mutex);
    return std::exchange(held.messages, {});
}

void discardWarnings()
{
    HeldWarnings& held = heldWarnings();
    const std::lock_guard<std::mutex> lock(held.mutex);
    held.messages.clear();
}

} // namespace volclip
