#include "volclip/render/ShaderSource.h"

#include "volclip/core/Error.h"

#include <regex>
#include <set>
#include <sstream>

namespace volclip::render {

SourceLocation ShaderSource::locate(int outputLine) const
{
    if (outputLine < 1 || outputLine > int(lineMap.size())) return {"?", outputLine};
    return lineMap[std::size_t(outputLine - 1)];
}

std::string ShaderSource::translateLog(const std::string& log) const
{
    // Mesa writes "0:17(5):", NVIDIA "0(17) :"; both start with the source-string index.
    static const std::regex kReference(R"((^|\n)\s*\d+[:(](\d+)\)?)");
    std::string out;
    auto begin = log.cbegin();
    for (std::sregex_iterator it(log.begin(), log.end(), kReference), end; it != end; ++it) {
        const auto& match = *it;
        out.append(begin, match[0].first);
        const SourceLocation where = locate(std::stoi(match[2].str()));
        out += match[1].str() + where.file + ":" + std::to_string(where.line);
        begin = match[0].second;
    }
    out.append(begin, log.cend());
    return out;
}

namespace {

struct Expander {
    const ShaderFileProvider& files;
    std::set<std::string> included;
    std::vector<std::string> stack;
    ShaderSource result;

    void emit(const std::string& line, const std::string& file, int lineNumber)
    {
        result.text += line;
        result.text += '\n';
        result.lineMap.push_back({file, lineNumber});
    }

    void expand(const std::string& name, const std::vector<std::string>* defines)
    {
        const auto text = files(name);
        if (!text) {
            const std::string from = stack.empty() ? "" : " (included from " + stack.back() + ")";
            throw Error("shader " + name + ": no such file" + from);
        }
        included.insert(name);
        stack.push_back(name);
        static const std::regex kInclude(R"re(^\s*#\s*include\s+"([^"]+)"\s*$)re");
        static const std::regex kVersion(R"(^\s*#\s*version\b.*$)");
        std::istringstream lines(*text);
        std::string line;
        int lineNumber = 0;
        bool definesPending = defines != nullptr;
        while (std::getline(lines, line)) {
            ++lineNumber;
            std::smatch match;
            if (std::regex_match(line, match, kInclude)) {
                if (!included.count(match[1].str())) expand(match[1].str(), nullptr);
                continue;
            }
            emit(line, name, lineNumber);
            if (definesPending && std::regex_match(line, kVersion)) {
                for (const auto& define : *defines) emit("#define " + define, "<defines>", 0);
                definesPending = false;
            }
        }
        if (definesPending)
            throw Error("shader " + name + ": no #version line to put the defines after");
        stack.pop_back();
    }
};

} // namespace

ShaderSource preprocessShader(const std::string& name, const std::vector<std::string>& defines,
                              const ShaderFileProvider& files)
{
    Expander expander{files, {}, {}, {}};
    expander.expand(name, &defines);
    return std::move(expander.result);
}

} // namespace volclip::render
