#pragma once

// Reading the JSON of presets and keyframe files: one object at a time, each key named by its
// path in messages. Private to the library.

#include "volclip/core/Error.h"
#include "volclip/core/Names.h"
#include "volclip/io/Folders.h"
#include "volclip/render/Overlay.h"
#include "volclip/scene/LabelSelection.h"
#include "volclip/scene/Text.h"
#include "volclip/segmentation/LabelSelection.h"

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace volclip::scene::detail {

namespace fs = std::filesystem;
using nlohmann::json;

/// Reads one JSON object of a preset, naming every key it complains about by its path
/// (`clip.objects[1].technique`); `finish` rejects the keys it was not asked for.
class Reader {
public:
    Reader(const json& value, std::string path, const fs::path& file)
        : value_(value), path_(std::move(path)), file_(file)
    {
        if (!value_.is_object()) failHere("expected an object { ... }");
    }

    bool has(const char* key) const { return value_.contains(key); }

    [[noreturn]] void fail(const std::string& key, const std::string& problem) const
    {
        throw Error(file_.string() + ": " + pathOf(key) + ": " + problem);
    }
    [[noreturn]] void failHere(const std::string& problem) const
    {
        throw Error(file_.string() + ": " + (path_.empty() ? "the preset" : path_) + ": " +
                    problem);
    }
    std::string pathOf(const std::string& key) const
    {
        return path_.empty() ? key : path_ + "." + key;
    }

    const json& take(const char* key)
    {
        // Callers ask has() first for optional keys: a key taken without is required.
        if (!value_.contains(key)) fail(key, "missing (required here)");
        used_.insert(key);
        return value_.at(key);
    }

    std::string string(const char* key)
    {
        const json& v = take(key);
        if (!v.is_string()) fail(key, "expected a string");
        return v.get<std::string>();
    }
    std::string choice(const char* key, const std::vector<std::string>& allowed)
    {
        const std::string v = string(key);
        if (std::find(allowed.begin(), allowed.end(), v) != allowed.end()) return v;
        std::string list;
        for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(key, "\"" + v + "\" is not one of " + list);
    }
    template <class Enum>
    Enum named(const char* key)
    {
        return *valueNamed<Enum>(choice(key, namesOf<Enum>()));
    }
    double number(const char* key, double lo, double hi)
    {
        const json& v = take(key);
        if (!v.is_number()) fail(key, "expected a number");
        const double x = v.get<double>();
        if (!(x >= lo && x <= hi))
            fail(key, formatNumbers({x}) + " is outside " + formatNumbers({lo}) + " .. " +
                          formatNumbers({hi}));
        return x;
    }
    /// A number kept as a float, compared as one: 0.01 saved from a float field reads back
    /// as 0.009999999776..., which is 0.01f.
    float floatNumber(const char* key, double lo, double hi)
    {
        const json& v = take(key);
        if (!v.is_number()) fail(key, "expected a number");
        const double x = v.get<double>();
        const auto f = float(x);
        if (!(f >= float(lo) && f <= float(hi)))
            fail(key, formatNumbers({x}) + " is outside " + formatNumbers({lo}) + " .. " +
                          formatNumbers({hi}));
        return f;
    }
    int integer(const char* key, int lo, int hi)
    {
        const json& v = take(key);
        if (!v.is_number_integer()) fail(key, "expected a whole number");
        const auto x = v.get<long long>();
        if (x < lo || x > hi)
            fail(key, std::to_string(x) + " is outside " + std::to_string(lo) + " .. " +
                          std::to_string(hi));
        return int(x);
    }
    bool boolean(const char* key)
    {
        const json& v = take(key);
        if (!v.is_boolean()) fail(key, "expected true or false");
        return v.get<bool>();
    }
    std::vector<double> numbers(const char* key, std::size_t count)
    {
        const json& v = take(key);
        const auto problem = "expected " + std::to_string(count) + " numbers [...]";
        if (!v.is_array() || v.size() != count) fail(key, problem);
        std::vector<double> out;
        for (const json& x : v) {
            if (!x.is_number()) fail(key, problem);
            out.push_back(x.get<double>());
        }
        return out;
    }
    /// [r, g, b] with each in 0..1, or "#rrggbb".
    glm::vec3 colour(const char* key)
    {
        const json& v = take(key);
        try {
            if (v.is_string()) return parseColour(v.get<std::string>(), pathOf(key));
        } catch (const Error& e) {
            throw Error(file_.string() + ": " + e.what());
        }
        used_.erase(key);
        const std::vector<double> c = numbers(key, 3);
        for (double x : c)
            if (!(x >= 0.0 && x <= 1.0)) fail(key, "each of r, g, b must be in 0..1");
        return glm::vec3(glm::dvec3(c[0], c[1], c[2]));
    }
    /// Label IDs and names of the label table, "37,38,41-44,Left-Hippocampus".
    /// Labels by ID, range or name of the label table, a name with alternatives separated by
    /// '|': a string "37,38,Left-Hippocampus|Hippocampus_L", or a list of such strings and IDs.
    LabelSelection labelSelection(const char* key)
    {
        const json& v = take(key);
        std::vector<std::string> items;
        if (v.is_string()) {
            items.push_back(v.get<std::string>());
        } else if (v.is_array() && !v.empty()) {
            for (const json& item : v) {
                if (item.is_string())
                    items.push_back(item.get<std::string>());
                else if (item.is_number_integer())
                    items.push_back(std::to_string(item.get<long long>()));
                else
                    fail(key, "expected label IDs and names: \"37,38\" or [\"Hippocampus_L\", 38]");
            }
        } else {
            fail(key, "expected label IDs and names: \"37,38\" or [\"Hippocampus_L\", 38]");
        }
        LabelSelection selection;
        std::set<std::uint16_t> ids;
        for (const std::string& item : items) {
            try {
                // A list's string is one name (commas and all) unless it is IDs or a range.
                const bool numeric = item.find_first_not_of("0123456789,- \t") == std::string::npos;
                const LabelSelection part = v.is_array() && !numeric
                                                ? parseLabelNames(item, pathOf(key), false)
                                                : parseLabelSelection(item, pathOf(key));
                ids.insert(part.ids.begin(), part.ids.end());
                for (const std::string& name : part.names)
                    if (std::find(selection.names.begin(), selection.names.end(), name) ==
                        selection.names.end())
                        selection.names.push_back(name);
            } catch (const Error& e) {
                throw Error(file_.string() + ": " + e.what());
            }
        }
        selection.ids.assign(ids.begin(), ids.end());
        return selection;
    }
    /// Label IDs, "37,38,41-44".
    LabelIds labelIds(const char* key)
    {
        const std::string v = string(key);
        try {
            return segmentation::parseLabelIds(v, pathOf(key));
        } catch (const Error& e) {
            throw Error(file_.string() + ": " + e.what());
        }
    }
    glm::dvec3 vector(const char* key)
    {
        const auto v = numbers(key, 3);
        return {v[0], v[1], v[2]};
    }
    /// An existing file: absolute, beside the preset, or in a data folder.
    std::string file(const char* key, bool folderAllowed = false)
    {
        return existingFile(string(key), key, folderAllowed);
    }
    /// A built-in colour map's name, else an existing colour table file found as file() finds
    /// one.
    std::string colourMap(const char* key)
    {
        const std::string v = string(key);
        if (valueNamed<render::ColourMapName>(v)) return v;
        try {
            return existingFile(v, key, false);
        } catch (const Error& e) {
            throw Error(std::string(e.what()) + "; nor is it a built-in colour map (" +
                        nameList<render::ColourMapName>() + ")");
        }
    }
    /// A list of existing files, each found as file() finds one.
    std::vector<std::string> files(const char* key)
    {
        const json& v = take(key);
        if (!v.is_array()) fail(key, "expected a list of paths [\"...\", ...]");
        std::vector<std::string> out;
        for (std::size_t i = 0; i < v.size(); ++i) {
            const std::string item = std::string(key) + "[" + std::to_string(i) + "]";
            if (!v[i].is_string()) fail(item, "expected a path (a string)");
            out.push_back(existingFile(v[i].get<std::string>(), item, false));
        }
        return out;
    }
    /// A list of points [[x, y, z], ...] (mm).
    std::vector<glm::dvec3> points(const char* key)
    {
        const json& v = take(key);
        const std::string problem = "expected a list of points [[x, y, z], ...]";
        if (!v.is_array()) fail(key, problem);
        std::vector<glm::dvec3> out;
        for (const json& p : v) {
            if (!p.is_array() || p.size() != 3) fail(key, problem);
            glm::dvec3 point;
            for (int i = 0; i < 3; ++i) {
                if (!p[std::size_t(i)].is_number()) fail(key, problem);
                point[i] = p[std::size_t(i)].get<double>();
            }
            out.push_back(point);
        }
        return out;
    }
    Reader object(const char* key) { return Reader(take(key), pathOf(key), file_); }
    std::vector<Reader> objects(const char* key)
    {
        const json& v = take(key);
        if (!v.is_array()) fail(key, "expected a list [ {...}, ... ]");
        std::vector<Reader> out;
        for (std::size_t i = 0; i < v.size(); ++i)
            out.emplace_back(v[i], pathOf(key) + "[" + std::to_string(i) + "]", file_);
        return out;
    }

    void finish() const
    {
        for (auto it = value_.begin(); it != value_.end(); ++it)
            if (!used_.count(it.key())) fail(it.key(), "unknown key");
    }

    const fs::path& presetFile() const { return file_; }

private:
    /// `given` found as file() finds it; `key` (a key, or "key[i]") names it in messages.
    std::string existingFile(const fs::path& given, const std::string& key,
                             bool folderAllowed) const
    {
        std::vector<fs::path> candidates;
        if (given.is_absolute()) {
            candidates.push_back(given);
        } else {
            candidates.push_back(file_.parent_path() / given);
            for (const fs::path& folder : io::dataFolders()) candidates.push_back(folder / given);
        }
        std::error_code error;
        for (const fs::path& candidate : candidates)
            if (fs::is_regular_file(candidate, error) ||
                (folderAllowed && fs::is_directory(candidate, error)))
                return candidate.lexically_normal().string();
        std::string looked;
        for (const fs::path& candidate : candidates)
            looked += (looked.empty() ? "" : ", ") + candidate.lexically_normal().string();
        fail(key, given.string() + " not found (looked for " + looked + ")");
    }

    const json& value_;
    std::string path_;
    fs::path file_;
    std::set<std::string> used_;
};

} // namespace volclip::scene::detail
