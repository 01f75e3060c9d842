// The clip technique table (render/src clip/ClipTechniques.cpp) against the technique names and
// the shaders; no GL needed.
#include "clip/ClipTechniques.h"

#include "volclip/render/Bindings.h"
#include "volclip/render/ShaderSource.h"

#include <gtest/gtest.h>

using namespace volclip;
using namespace volclip::render;

TEST(ClipTechniquesTest, OneRowPerTechniqueInTheEnumsOrderOfTheRightFamily)
{
    const auto table = clipTechniqueTable();
    const auto& names = NameTable<ClipTechnique>::entries;
    ASSERT_EQ(table.size(), names.size());
    for (std::size_t i = 0; i < table.size(); ++i) {
        SCOPED_TRACE(names[i].name);
        EXPECT_EQ(table[i].technique, names[i].value);
        EXPECT_EQ(table[i].family == ClipFamily::DepthLayers, isDepthTechnique(table[i].technique));
        EXPECT_NE(table[i].make, nullptr);
    }
}

TEST(ClipTechniquesTest, EveryTechniqueHasItsGlslWithItsFamilysHooks)
{
    const ShaderFileProvider files = builtinShaderFiles();
    const auto list = files("clip_techniques.glsl");
    ASSERT_TRUE(list.has_value());
    for (const ClipTechniqueRow& row : clipTechniqueTable()) {
        const std::string token = shaderToken(clipTechniqueName(row.technique));
        std::string file = "clip_" + token + ".glsl";
        for (char& c : file) c = char(std::tolower(static_cast<unsigned char>(c)));
        SCOPED_TRACE(file);
        EXPECT_NE(list->find("#include \"" + file + "\""), std::string::npos);
        const auto text = files(file);
        ASSERT_TRUE(text.has_value());
        EXPECT_NE(text->find("#ifdef CLIP_HAS_" + token), std::string::npos);
        const std::string hook =
            row.family == ClipFamily::DepthLayers ? "clipDepthBegin_" : "clipVoxelSafeT_";
        EXPECT_NE(text->find(hook + token + "("), std::string::npos);
    }
    // The whole ray caster expands with them.
    const ShaderSource source = preprocessShader("raycast.frag", {"CLIP"}, files);
    EXPECT_NE(source.text.find("clipVoxelSafeT_VOXEL_DISTANCE"), std::string::npos);
}
