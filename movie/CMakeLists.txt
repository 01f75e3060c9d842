# Movies of scenes (docs/movies.md): each frame's scene rendered by the ray caster, encoded on a
# thread of its own (H.264 MP4 and MJPEG AVI through OpenCV's FFmpeg backend, or PNG frames).
# For the command line, the viewer and the Python module alike.
add_library(volclip_movie
    src/MovieWriter.cpp
    src/MovieFrames.cpp
)
add_library(volclip::movie ALIAS volclip_movie)
target_include_directories(volclip_movie PUBLIC include)
target_link_libraries(volclip_movie
    PUBLIC volclip::scene_gpu volclip::scene volclip::render volclip::io
    PRIVATE opencv_core opencv_imgproc opencv_videoio Threads::Threads volclip_warnings)
