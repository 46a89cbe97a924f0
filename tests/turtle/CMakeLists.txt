# One line per test source; each is added by the change that brings it.
add_executable(turtle_tests
    turtle_test.cpp
    tubes_test.cpp
    triangulate_test.cpp
    subdivide_test.cpp
    export_test.cpp
)
target_link_libraries(turtle_tests PRIVATE sylva_turtle sylva_lsystem GTest::gtest_main)
target_compile_definitions(turtle_tests PRIVATE
    SYLVA_EXAMPLES_DIR="${CMAKE_SOURCE_DIR}/examples")
gtest_discover_tests(turtle_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS turtle)
