# sylva_turtle: from interpreted strings to plants (skeleton, organs) and skinned, subdivided
# meshes, and their export. Third-party libraries stay private to this folder.

find_package(glm REQUIRED)
find_package(CGAL REQUIRED)
find_package(TinyGLTF REQUIRED)

# OpenSubdiv: Debian 12's CMake package config names a static library the package does not
# ship, so the headers and libosdCPU are found directly.
find_path(SYLVA_OSD_INCLUDE_DIR opensubdiv/far/topologyRefiner.h REQUIRED)
find_library(SYLVA_OSD_CPU_LIBRARY NAMES osdCPU REQUIRED)
add_library(sylva_opensubdiv INTERFACE)
target_include_directories(sylva_opensubdiv INTERFACE ${SYLVA_OSD_INCLUDE_DIR})
target_link_libraries(sylva_opensubdiv INTERFACE ${SYLVA_OSD_CPU_LIBRARY})

# Each source on its own line; CGAL's heavy headers are confined to triangulate.cpp,
# OpenSubdiv's to subdivide.cpp, tinygltf's to export_gltf.cpp. atomic_file.cpp is the one
# writer of output files (temporary, fsync, rename), used by the exports and by render/.
set(SYLVA_TURTLE_SOURCES
    turtle.cpp
    skeleton.cpp
    tubes.cpp
    triangulate.cpp
    organs.cpp
    subdivide.cpp
    export_gltf.cpp
    export_obj.cpp
    atomic_file.cpp
)
add_library(sylva_turtle STATIC ${SYLVA_TURTLE_SOURCES})
# The turtle's state is written a double at a time and copied whole at every `[`; GCC's SLP
# vectoriser merges that copy into 16-byte loads, which cannot be forwarded from the pending
# 8-byte stores (a store-forwarding stall, measured at about 6% of interpret()).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    set_source_files_properties(turtle.cpp PROPERTIES COMPILE_OPTIONS -fno-tree-slp-vectorize)
endif()
target_include_directories(sylva_turtle PUBLIC ${SYLVA_ROOT_INCLUDE})
target_link_libraries(sylva_turtle
    PUBLIC sylva_lsystem
    PRIVATE glm::glm CGAL::CGAL TinyGLTF::TinyGLTF sylva_opensubdiv fmt::fmt Threads::Threads)
