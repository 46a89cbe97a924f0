# libFuzzer targets (clang only). Configured by scripts/fuzz.sh with -DSYLVA_FUZZ=ON; the root
# CMakeLists.txt then instruments every library with -fsanitize=fuzzer-no-link,address,undefined.

add_executable(grammar_fuzz grammar_fuzz.cpp)
target_link_libraries(grammar_fuzz PRIVATE sylva_lsystem)
# -fsanitize=fuzzer links libFuzzer's main(); the sanitizers come from the root's fuzz block.
target_compile_options(grammar_fuzz PRIVATE -fsanitize=fuzzer)
target_link_options(grammar_fuzz PRIVATE -fsanitize=fuzzer)
