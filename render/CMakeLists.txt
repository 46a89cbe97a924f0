# sylva_render: Embree ray tracing of plant scenes into images written with OpenImageIO.
# Embree, OpenImageIO and TBB stay private to this folder.

# Debian 12's Embree is version 3 (embree3/rtcore.h).
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
# OpenImageIO's CMake config on Debian 12 lists /usr/include/opencv4, which only libopencv-dev
# provides; its pkg-config file has no such entry, so that is what is used.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYLVA_OIIO REQUIRED IMPORTED_TARGET OpenImageIO)

set(SYLVA_RENDER_SOURCES
    image.cpp
    camera.cpp
    scene.cpp
    render.cpp
)
add_library(sylva_render STATIC ${SYLVA_RENDER_SOURCES})
target_include_directories(sylva_render PUBLIC ${SYLVA_ROOT_INCLUDE})
target_link_libraries(sylva_render
    PUBLIC sylva_turtle
    PRIVATE embree TBB::tbb PkgConfig::SYLVA_OIIO fmt::fmt Threads::Threads)
