# The volclip Python module (docs/python.md): a pybind11 extension over the scene library, for
# Debian's Python 3 (/usr/bin/python3, not whatever python3 is first on PATH). It is built as the
# package build/python/volclip/ (__init__.py and _volclip*.so), so that
# `PYTHONPATH=build/python /usr/bin/python3 -c "import volclip"` works, and
# `cmake --install build --prefix P` puts the package into P's site-packages.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the volclip module is for")
endif()
find_package(Python 3 COMPONENTS Interpreter Development.Module)
if(NOT Python_FOUND OR NOT Python_Development.Module_FOUND)
    message(FATAL_ERROR "The volclip Python module needs Python 3's headers: install the Debian "
        "package python3-dev (apt-get install python3-dev pybind11-dev python3-numpy), or "
        "configure with -DVOLCLIP_PYTHON=OFF")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
    message(FATAL_ERROR "The volclip Python module needs pybind11: install the Debian package "
        "pybind11-dev (apt-get install pybind11-dev python3-dev python3-numpy), or configure with "
        "-DVOLCLIP_PYTHON=OFF")
endif()

set(packageDir ${CMAKE_BINARY_DIR}/python/volclip)
# NO_EXTRAS: no link-time optimization (the static libraries are built without it).
pybind11_add_module(volclip_python MODULE NO_EXTRAS
    src/Module.cpp
    src/Arrays.cpp
    src/Data.cpp
    src/ClipBindings.cpp
    src/TagsBindings.cpp
    src/OverlayBindings.cpp
    src/PyScene.cpp
    src/SceneBindings.cpp
    src/MovieBindings.cpp
    src/Gl.cpp
)
# volclip.__version__, the project's version (CMakeLists.txt), as `volclip --version` prints it.
target_compile_definitions(volclip_python PRIVATE VOLCLIP_VERSION="${PROJECT_VERSION}")
set_target_properties(volclip_python PROPERTIES
    OUTPUT_NAME _volclip
    LIBRARY_OUTPUT_DIRECTORY ${packageDir})
target_link_libraries(volclip_python PRIVATE
    volclip::movie volclip::scene_gpu volclip::scene volclip::render volclip::reference volclip::segmentation
    volclip::io volclip_warnings)

# The package's Python files beside the extension, copied at build time (a change to one is
# picked up by the next build).
set(packageSources __init__.py _calls.py batch.py)
set(packageCopies)
foreach(source ${packageSources})
    add_custom_command(OUTPUT ${packageDir}/${source}
        COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/volclip/${source}
            ${packageDir}/${source}
        DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/volclip/${source}
        COMMENT "Copying the volclip Python package's ${source}"
        VERBATIM)
    list(APPEND packageCopies ${packageDir}/${source})
endforeach()
add_custom_target(volclip_python_package ALL DEPENDS ${packageCopies})
add_dependencies(volclip_python volclip_python_package)

# site-packages relative to the install prefix: Debian's system scheme (lib/python3/dist-packages)
# where there is one, else the standard one (lib/python3.X/site-packages).
execute_process(
    COMMAND ${Python_EXECUTABLE} -c
        "import sysconfig; s = 'deb_system' if 'deb_system' in sysconfig.get_scheme_names() else 'posix_prefix'; print(sysconfig.get_path('platlib', s, vars={'platbase': '.', 'base': '.'}))"
    OUTPUT_VARIABLE defaultInstallDir OUTPUT_STRIP_TRAILING_WHITESPACE)
string(REGEX REPLACE "^\\./" "" defaultInstallDir "${defaultInstallDir}")
set(VOLCLIP_PYTHON_INSTALL_DIR "${defaultInstallDir}" CACHE STRING
    "Where `cmake --install` puts the volclip package, relative to the prefix")
install(TARGETS volclip_python LIBRARY DESTINATION ${VOLCLIP_PYTHON_INSTALL_DIR}/volclip
    COMPONENT python)
list(TRANSFORM packageSources PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/volclip/)
install(FILES ${packageSources}
    DESTINATION ${VOLCLIP_PYTHON_INSTALL_DIR}/volclip COMPONENT python)
