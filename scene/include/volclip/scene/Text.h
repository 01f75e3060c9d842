#pragma once

#include "volclip/core/Error.h"
#include "volclip/render/ClipObject.h"
#include "volclip/core/Names.h"

#include <glm/glm.hpp>

#include <initializer_list>
#include <string>

/// The text forms of scene values that flags, presets and scripts share. Each parser names
/// `what` (a flag, a preset key) and the text in its Error.
namespace volclip::scene {

/// "512x512" -> (512, 512), each 1..16384.
glm::ivec2 parseSize(const std::string& text, const std::string& what);

/// "0.1,0.2,0.3" (each 0..1) or "#1a334d" -> colour.
glm::vec3 parseColour(const std::string& text, const std::string& what);

/// "1,2,3" -> vector.
glm::dvec3 parseVector(const std::string& text, const std::string& what);

/// "X,Y,Z,NX,NY,NZ" (world mm; the side the normal points to is kept) -> plane.
render::ClipPlane parseClipPlane(const std::string& text, const std::string& what);

/// Numbers as the parsers read them back, "1,2.5,-3" (9 significant digits).
std::string formatNumbers(std::initializer_list<double> values);

/// The enum value named `text` (NameTable), or an Error listing the names.
template <class Enum>
Enum parseNamed(const std::string& text, const std::string& what)
{
    if (const auto value = valueNamed<Enum>(text)) return *value;
    throw Error(what + " " + text + ": expected one of " + nameList<Enum>());
}

} // namespace volclip::scene
