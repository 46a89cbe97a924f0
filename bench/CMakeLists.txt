# Google Benchmark programs, one per library, with the figures bench/README.md records. None
# is a CTest test: run them by hand. lsystem_bench: derivation speed, text output, string
# memory.
add_executable(lsystem_bench
    lsystem_bench.cpp
)
target_link_libraries(lsystem_bench PRIVATE sylva_lsystem benchmark::benchmark)

# turtle_bench (turtle interpretation speed) and mesh_bench (tubes, refinement, stencils, export
# on a synthetic cage and on real plants); run by hand.
if(TARGET sylva_turtle)
    foreach(bench turtle_bench mesh_bench)
        add_executable(${bench} ${bench}.cpp)
        target_link_libraries(${bench} PRIVATE sylva_turtle sylva_lsystem benchmark::benchmark)
        target_compile_definitions(${bench} PRIVATE
            SYLVA_EXAMPLES_DIR="${CMAKE_SOURCE_DIR}/examples")
    endforeach()
endif()

# render_bench: Embree throughput, renderer throughput and frame times, BVH build and refit,
# an instanced forest; a plain program printing a summary, run by hand.
# It reads the renderer's private Embree side (render/embree_scene.h) to trace the same scene
# with Embree alone, so it links Embree and TBB itself.
if(TARGET sylva_render AND TARGET sylva_studio)
    find_package(embree 3 REQUIRED)
    find_package(TBB REQUIRED)
    add_executable(render_bench
        render_bench.cpp
    )
    # sylva_studio: the plant is built by the program's own pipeline (studio/plant_build.h).
    target_link_libraries(render_bench PRIVATE sylva_studio sylva_render sylva_turtle
                          sylva_lsystem embree TBB::tbb)
    target_compile_definitions(render_bench PRIVATE
        SYLVA_EXAMPLES_DIR="${CMAKE_SOURCE_DIR}/examples")
endif()

# animate_bench: keyframe evaluation, forward kinematics, skinning, the per-frame path of the
# default tree, IK solvers, wind and growth (the motion library's speed targets); run by hand.
if(TARGET sylva_animate AND TARGET sylva_studio)
    add_executable(animate_bench
        animate_bench.cpp
        animate_bench_tracks.cpp
        animate_bench_ik.cpp
        animate_bench_growth.cpp
    )
    target_link_libraries(animate_bench PRIVATE sylva_animate sylva_studio sylva_render sylva_turtle
                          sylva_lsystem benchmark::benchmark TBB::tbb)
    target_compile_definitions(animate_bench PRIVATE
        SYLVA_EXAMPLES_DIR="${CMAKE_SOURCE_DIR}/examples")
endif()
