# Google Benchmark programs for the targets of issue 2, section 7. Not a CTest test: run
# build/bench/lsystem_bench by hand (see bench/README.md).
add_executable(lsystem_bench
    lsystem_bench.cpp
)
target_link_libraries(lsystem_bench PRIVATE sylva_lsystem benchmark::benchmark)
