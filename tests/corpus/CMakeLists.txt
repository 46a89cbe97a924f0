# Tests over the real cpfg models of ../shared/corpus/vlab-cpfg/, registered only when that
# folder is present (they read it at run time and are not part of the project).
add_executable(corpus_tests corpus_test.cpp)
target_link_libraries(corpus_tests PRIVATE sylva_lsystem GTest::gtest_main)
target_compile_definitions(corpus_tests PRIVATE SYLVA_CORPUS_DIR="${SYLVA_CORPUS_DIR}")
gtest_discover_tests(corpus_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS corpus)
