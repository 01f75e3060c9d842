# Giving a built scene to the GPU renderer: the one place where scene meets render (render does
# not know scenes, scene does not know GL).
add_library(volclip_scene_gpu INTERFACE)
add_library(volclip::scene_gpu ALIAS volclip_scene_gpu)
target_include_directories(volclip_scene_gpu INTERFACE include)
target_link_libraries(volclip_scene_gpu INTERFACE volclip::scene volclip::render)
