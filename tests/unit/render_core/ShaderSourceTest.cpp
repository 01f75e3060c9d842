#include "volclip/core/Error.h"
#include "volclip/render/ShaderSource.h"

#include <gtest/gtest.h>

#include <map>

using namespace volclip::render;

namespace {

ShaderFileProvider filesFrom(std::map<std::string, std::string> files)
{
    return [files](const std::string& name) -> std::optional<std::string> {
        const auto it = files.find(name);
        if (it == files.end()) return std::nullopt;
        return it->second;
    };
}

} // namespace

TEST(ShaderSourceTest, ExpandsIncludesOnceAndPutsDefinesAfterVersion)
{
    const auto files = filesFrom({
        {"main.frag",
         "#version 450 core\n#include \"a.glsl\"\n#include \"b.glsl\"\nvoid main() {}\n"},
        {"a.glsl", "float a;\n#include \"b.glsl\"\n"},
        {"b.glsl", "float b;\n"},
    });
    const ShaderSource source = preprocessShader("main.frag", {"MIP", "STEPS 4"}, files);
    EXPECT_EQ(
        source.text,
        "#version 450 core\n#define MIP\n#define STEPS 4\nfloat a;\nfloat b;\nvoid main() {}\n");
    ASSERT_EQ(source.lineMap.size(), 6u);
    EXPECT_EQ(source.locate(4).file, "a.glsl");
    EXPECT_EQ(source.locate(4).line, 1);
    EXPECT_EQ(source.locate(5).file, "b.glsl");
    EXPECT_EQ(source.locate(6).file, "main.frag");
    EXPECT_EQ(source.locate(6).line, 4);
}

TEST(ShaderSourceTest, TranslatesMesaAndNvidiaLogLines)
{
    const auto files = filesFrom({
        {"main.frag", "#version 450 core\n#include \"clip.glsl\"\nvoid main() {}\n"},
        {"clip.glsl", "float x;\nfloat y = z;\n"},
    });
    const ShaderSource source = preprocessShader("main.frag", {}, files);
    EXPECT_EQ(source.translateLog("0:3(11): error: `z' undeclared"),
              "clip.glsl:2(11): error: `z' undeclared");
    EXPECT_EQ(source.translateLog("0(3) : error C1008: undefined variable \"z\""),
              "clip.glsl:2 : error C1008: undefined variable \"z\"");
}

TEST(ShaderSourceTest, MissingIncludeIsAnErrorAndCyclesEnd)
{
    const auto missing = filesFrom({{"main.frag", "#version 450\n#include \"nope.glsl\"\n"}});
    try {
        preprocessShader("main.frag", {}, missing);
        FAIL() << "expected an error";
    } catch (const volclip::Error& e) {
        EXPECT_NE(std::string(e.what()).find("nope.glsl"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("main.frag"), std::string::npos) << e.what();
    }
    const auto cycle = filesFrom({{"main.frag", "#version 450\n#include \"a.glsl\"\n"},
                                  {"a.glsl", "#include \"b.glsl\"\n"},
                                  {"b.glsl", "#include \"a.glsl\"\n"}});
    // Each file is expanded once, so a cycle ends instead of recursing forever.
    const ShaderSource source = preprocessShader("main.frag", {}, cycle);
    EXPECT_EQ(source.text, "#version 450\n");
}

TEST(ShaderSourceTest, BuiltinShadersAreEmbeddedAndExpand)
{
    const auto files = builtinShaderFiles();
    ASSERT_TRUE(files("raycast.frag").has_value());
    ASSERT_TRUE(files("volume.glsl").has_value());
    const ShaderSource source = preprocessShader("raycast.frag", {"SHADING"}, files);
    EXPECT_NE(source.text.find("vec3 shade("), std::string::npos);
    EXPECT_EQ(source.text.find("#include"), std::string::npos);
}
