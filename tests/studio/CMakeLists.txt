# End-to-end tests of the `sylva` program: run the built binary, check stdout, stderr and the
# exit code.
add_executable(studio_tests
    expand_cli_test.cpp
)
target_link_libraries(studio_tests PRIVATE GTest::gtest_main)
target_compile_definitions(studio_tests PRIVATE SYLVA_BIN="$<TARGET_FILE:sylva>")
add_dependencies(studio_tests sylva)
gtest_discover_tests(studio_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS studio)
