# render/core: scene description shared by the GPU renderer and the CPU reference (no GL).
set(VOLCLIP_SHADER_FILES
    fullscreen.vert
    raycast.frag
    slices.vert
    slices.frag
    slices_compose.frag
    include/volume.glsl
    include/transfer_function.glsl
    include/shading.glsl
    include/compositing.glsl
    include/clip.glsl
    include/wireframe.glsl
    include/tags.glsl
    include/fade.glsl
    include/overlay.glsl
    include/occupancy.glsl
    include/stages.glsl
    include/clip_depth_single.glsl
    include/clip_depth_pair.glsl
    include/clip_depth_peel.glsl
    include/clip_voxel_binary.glsl
    include/clip_voxel_distance.glsl
    clip_layer.vert
    clip_layer.frag
    clip_fragments.frag
    clip_sort.comp
)
list(TRANSFORM VOLCLIP_SHADER_FILES PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/shaders/" OUTPUT_VARIABLE shaderPaths)
set(embedded ${CMAKE_CURRENT_BINARY_DIR}/EmbeddedShaders.cpp)
if(VOLCLIP_SHADERS_FROM_SOURCE)
    set(shaderProvider core/src/ShaderFilesFromSource.cpp)
else()
    # '|'-separated: a ';' list would be split into separate shell words.
    string(REPLACE ";" "|" shaderFileArgument "${VOLCLIP_SHADER_FILES}")
    add_custom_command(OUTPUT ${embedded}
        COMMAND ${CMAKE_COMMAND} -DOUTPUT=${embedded}
            -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/shaders
            "-DFILES=${shaderFileArgument}"
            -P ${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake
        DEPENDS ${shaderPaths} ${PROJECT_SOURCE_DIR}/cmake/EmbedShaders.cmake
        COMMENT "Embedding shaders"
        VERBATIM)
    set(shaderProvider ${embedded})
endif()

add_library(volclip_render_core
    core/src/Camera.cpp
    core/src/TransferFunction.cpp
    core/src/BlockGrid.cpp
    core/src/RayGeometry.cpp
    core/src/Tags.cpp
    core/src/Fade.cpp
    core/src/Overlay.cpp
    core/src/ClipObject.cpp
    core/src/ClipTransforms.cpp
    core/src/RayMeshIntersector.cpp
    core/src/ShaderSource.cpp
    core/src/Bindings.cpp
    core/src/BuiltinShaders.cpp
    ${shaderProvider}
)
add_library(volclip::render_core ALIAS volclip_render_core)
target_include_directories(volclip_render_core PUBLIC core/include)
target_link_libraries(volclip_render_core PUBLIC volclip::io PRIVATE volclip_warnings)
# The watertight ray-triangle test relies on each product being rounded on its own, so that two
# triangles sharing an edge compute exact negations of one edge function; a fused multiply-add
# (the default contraction on targets that have one) breaks that.
set_source_files_properties(core/src/RayMeshIntersector.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
if(VOLCLIP_SHADERS_FROM_SOURCE)
    target_compile_definitions(volclip_render_core PRIVATE
        VOLCLIP_SHADER_DIR="${CMAKE_CURRENT_SOURCE_DIR}/shaders")
endif()

# render/gl: RAII GL objects and contexts (headless EGL, GLFW window).
add_library(volclip_gl
    gl/src/Debug.cpp
    gl/src/Program.cpp
    gl/src/Texture3D.cpp
    gl/src/Readback.cpp
    gl/src/Memory.cpp
    gl/src/HeadlessContext.cpp
    gl/src/WindowContext.cpp
)
add_library(volclip::gl ALIAS volclip_gl)
target_include_directories(volclip_gl PUBLIC gl/include)
target_link_libraries(volclip_gl PUBLIC PkgConfig::EPOXY volclip::render_core
    PRIVATE volclip_warnings PkgConfig::GLFW)

# render: the GPU ray caster.
add_library(volclip_render
    src/RayCaster.cpp
    src/DrawRects.cpp
    src/stages/TagStage.cpp
    src/stages/FadeStage.cpp
    src/stages/OverlayStage.cpp
    src/stages/SliceCompositor.cpp
    src/stages/ClipStage.cpp
    src/clip/ClipTechniques.cpp
    src/clip/ScreenRect.cpp
    src/clip/LayerTargets.cpp
    src/clip/DepthLayers.cpp
    src/clip/DepthSingle.cpp
    src/clip/DepthPair.cpp
    src/clip/DepthPeel.cpp
    src/clip/VoxelVolume.cpp
    src/clip/VoxelBinary.cpp
    src/clip/VoxelDistance.cpp
)
add_library(volclip::render ALIAS volclip_render)
target_include_directories(volclip_render PUBLIC include PRIVATE src)
target_link_libraries(volclip_render PUBLIC volclip::gl volclip::render_core PRIVATE volclip_warnings)

# render/reference: the CPU reference renderer, the oracle of the tests (no GL).
add_library(volclip_reference reference/src/ReferenceRenderer.cpp)
add_library(volclip::reference ALIAS volclip_reference)
target_include_directories(volclip_reference PUBLIC reference/include)
target_link_libraries(volclip_reference PUBLIC volclip::render_core
    PRIVATE volclip_warnings Threads::Threads)
