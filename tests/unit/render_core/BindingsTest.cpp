#include "volclip/render/Bindings.h"
#include "volclip/render/ClipObject.h"
#include "volclip/render/ShaderSource.h"

#include <gtest/gtest.h>

#include <map>
#include <regex>
#include <set>
#include <sstream>

using namespace volclip;
using namespace volclip::render;

namespace {

/// The prelude as name -> value text.
std::map<std::string, std::string> preludeDefines()
{
    std::map<std::string, std::string> defines;
    for (const std::string& line : shaderPrelude()) {
        std::istringstream in(line);
        std::string name, value;
        in >> name >> value;
        EXPECT_FALSE(defines.count(name)) << name << " is defined twice";
        defines[name] = value;
    }
    return defines;
}

/// Every built-in shader file's text, by name.
std::map<std::string, std::string> shaderTexts()
{
    std::map<std::string, std::string> texts;
    const ShaderFileProvider files = builtinShaderFiles();
    for (const std::string& name : builtinShaderNames()) {
        const auto text = files(name);
        EXPECT_TRUE(text.has_value()) << name;
        if (text) texts[name] = *text;
    }
    return texts;
}

/// The minimum numbers of each kind an OpenGL 4.5 implementation has (its specification's
/// tables of implementation-dependent limits): combined texture image units, image units,
/// shader storage buffer bindings, vertex attributes, draw buffers.
int glMinimum(BindingKind kind)
{
    switch (kind) {
    case BindingKind::TextureUnit: return 80;
    case BindingKind::ImageUnit: return 8;
    case BindingKind::StorageBuffer: return 8;
    case BindingKind::VertexAttribute: return 16;
    case BindingKind::FragmentOutput: return 8;
    }
    return 0;
}

} // namespace

TEST(BindingsTest, TheTableIsInTheEnumsOrderWithOneNamePerKind)
{
    std::set<std::string> names;
    for (std::size_t i = 0; i < kBindings.size(); ++i) {
        EXPECT_EQ(std::size_t(kBindings[i].binding), i) << kBindings[i].name;
        EXPECT_TRUE(names.insert(bindingDefineName(kBindings[i])).second) << kBindings[i].name;
    }
}

TEST(BindingsTest, NoTwoBindingsOfOneProgramShareANumberHoweverManyClipObjects)
{
    // The layout for today's kMaxClipObjects and for larger ones: raising the limit must move
    // the bindings after a per-object range, never overlap them.
    for (int maxObjects = 1; maxObjects <= kMaxClipObjects + 8; ++maxObjects) {
        std::map<std::pair<BindingKind, BindingPrograms>, std::vector<int>> owner;
        for (const BindingRow& row : kBindings) {
            const int first = bindingNumberFor(row.binding, maxObjects);
            const int count = bindingCountFor(row.binding, maxObjects);
            EXPECT_EQ(count, row.perClipObject ? maxObjects
                             : row.perOverlay  ? kMaxOverlays
                                               : 1)
                << row.name;
            std::vector<int>& used = owner[{row.kind, row.programs}];
            for (int number = first; number < first + count; ++number) {
                if (number >= int(used.size())) used.resize(std::size_t(number) + 1, -1);
                EXPECT_EQ(used[std::size_t(number)], -1)
                    << row.name << " and " << kBindings[std::size_t(used[std::size_t(number)])].name
                    << " share number " << number << " with " << maxObjects << " clip objects";
                used[std::size_t(number)] = int(row.binding);
            }
        }
        if (maxObjects != kMaxClipObjects) continue;
        for (const auto& [group, used] : owner)
            EXPECT_LE(int(used.size()), glMinimum(group.first))
                << "more bindings of one kind than OpenGL 4.5 promises";
    }
    // Today's numbers, as the shaders see them.
    EXPECT_EQ(bindingNumber(Binding::Volume), 0u);
    EXPECT_EQ(bindingNumber(Binding::ClipVolumes, std::size_t(1)),
              bindingNumber(Binding::ClipVolumes) + 1);
}

TEST(BindingsTest, ThePreludeDefinesEveryLimitBindingTechniqueAndOperation)
{
    const auto defines = preludeDefines();
    for (const BindingRow& row : kBindings) {
        const auto found = defines.find(bindingDefineName(row));
        ASSERT_NE(found, defines.end()) << row.name;
        EXPECT_EQ(found->second, std::to_string(bindingNumber(row.binding))) << row.name;
    }
    EXPECT_EQ(defines.at("VOLCLIP_MAX_CLIP_OBJECTS"), std::to_string(kMaxClipObjects));
    EXPECT_EQ(defines.at("VOLCLIP_MAX_CLIP_PLANES"), std::to_string(kMaxClipPlanes));
    EXPECT_EQ(defines.at("VOLCLIP_CLIP_BLOCK_VOXELS"), std::to_string(kClipBlockVoxels));
    EXPECT_EQ(defines.at("VOLCLIP_TAG_PAIR_BITS"), std::to_string(kTagPairBits) + "u");
    EXPECT_EQ(defines.at("VOLCLIP_OCCUPIED_HAS_TAG"), std::to_string(kOccupiedHasTag) + "u");
    for (const auto& entry : NameTable<ClipTechnique>::entries)
        EXPECT_EQ(defines.at("VOLCLIP_TECHNIQUE_" + shaderToken(entry.name)),
                  std::to_string(int(entry.value)));
    for (const auto& entry : NameTable<ClipOperation>::entries)
        EXPECT_EQ(defines.at("VOLCLIP_OPERATION_" + shaderToken(entry.name)),
                  std::to_string(int(entry.value)));
    EXPECT_EQ(shaderToken("voxel-distance"), "VOXEL_DISTANCE");
}

TEST(BindingsTest, EveryVolclipNameTheShadersUseIsInThePrelude)
{
    const auto defines = preludeDefines();
    const auto texts = shaderTexts();
    ASSERT_GT(texts.size(), 10u);
    // A name followed by ## is the start of a pasted one (VOLCLIP_TECHNIQUE_##NAME): some
    // defined name must begin with it.
    static const std::regex kName(R"(\bVOLCLIP_[A-Z0-9_]*(\s*##)?)");
    int uses = 0;
    for (const auto& [file, text] : texts)
        for (std::sregex_iterator it(text.begin(), text.end(), kName), end; it != end; ++it) {
            ++uses;
            std::string name = (*it)[0].str();
            if ((*it)[1].matched) {
                name = name.substr(0, name.find_first_of(" \t#"));
                const auto next = defines.lower_bound(name);
                EXPECT_TRUE(next != defines.end() && next->first.rfind(name, 0) == 0)
                    << file << " pastes onto " << name << ", which no prelude name starts with";
            } else {
                EXPECT_TRUE(defines.count(name))
                    << file << " uses " << name << ", not in the prelude";
            }
        }
    EXPECT_GT(uses, 20);
}

TEST(BindingsTest, NoShaderWritesANumberTheTableOwns)
{
    // binding = 3, location = 0, local_size_x = 8: such numbers come from the prelude only.
    static const std::regex kLiteral(R"(\b(binding|location|local_size_[xyz])\s*=\s*[0-9])");
    for (const auto& [file, text] : shaderTexts())
        EXPECT_FALSE(std::regex_search(text, kLiteral)) << file << " writes a binding number";
}

TEST(BindingsTest, EachBindingNamesOneShaderVariable)
{
    // Two samplers (or images, buffers) on one table row would share its unit.
    static const std::regex kDeclaration(
        R"(binding\s*=\s*(VOLCLIP_[A-Z0-9_]+)[^)]*\)\s*(?:uniform|buffer|readonly|writeonly|coherent|\s)*\s*\w+\s+(\w+))");
    std::map<std::string, std::set<std::string>> variables;
    for (const auto& [file, text] : shaderTexts())
        for (std::sregex_iterator it(text.begin(), text.end(), kDeclaration), end; it != end; ++it)
            variables[(*it)[1].str()].insert((*it)[2].str());
    EXPECT_GE(variables.size(), 15u);
    for (const auto& [binding, names] : variables) {
        std::string list;
        for (const std::string& name : names) list += " " + name;
        EXPECT_EQ(names.size(), 1u) << binding << " binds" << list;
    }
}
