#pragma once

#include "stages/RayCasterStage.h"

#include "volclip/io/Grid.h"

#include <glm/glm.hpp>

namespace volclip::render {

/// View-aligned 3D-texture slicing, the compositor of Weiskopf et al. 2002 (SLICES in
/// slices.vert and slices.frag): planes orthogonal to the view direction through the volume's
/// bounding sphere, drawn front to back as instanced quads over the screen bounds of its box and
/// blended into a sum of their own (RGBA16F), which a last pass puts over the background.
class SliceCompositor final : public RayCasterStage {
public:
    explicit SliceCompositor(const io::Grid& volumeGrid) : grid_(volumeGrid) {}

    void addDefines(const ProgramShape& shape, std::vector<std::string>& defines) const override;
    /// The slice planes' uniforms of a slicing program.
    void bind(const gl::Program& program, const ProgramShape& shape,
              const StageFrame& frame) const override;
    std::size_t gpuBytes() const override;

    /// The programs of one set of slices: `program` inside the footprint, `unclipped` (when
    /// given) outside it, both bound for the frame (bind()).
    struct Pass {
        const gl::Program* program = nullptr;
        const gl::Program* unclipped = nullptr;
    };
    /// Draw the slices of each pass in turn, each pass under the ones before (the overlays shown
    /// on top first, then the anatomy), inside `footprint` (pixels of the viewport), then
    /// compose them into the bound draw framebuffer inside `viewport`. Leaves `volumeTexture` on
    /// its unit.
    void draw(const std::vector<Pass>& passes, glm::ivec4 footprint, const StageFrame& frame,
              glm::ivec4 viewport, GLuint volumeTexture);

private:
    /// The planes of a frame: the first one's distance from the eye and their spacing (mm),
    /// their count, and the screen rectangle (normalized device coordinates) they are drawn in.
    struct Planes {
        glm::dvec3 eye{0.0};
        glm::dvec3 forward{0.0};
        double firstMm = 0.0;
        double spacingMm = 1.0;
        int count = 1;
        glm::dvec2 low{-1.0};
        glm::dvec2 high{1.0};
    };
    Planes planes(const StageFrame& frame) const;
    void ensureTarget(glm::ivec2 size);

    io::Grid grid_;
    gl::Framebuffer framebuffer_;
    gl::Texture sum_;
    glm::ivec2 size_{0};
    gl::Program compose_;
};

} // namespace volclip::render
