# One line per test source; each is added by the change that brings it.
add_executable(render_tests
    render_test.cpp
    image_test.cpp
)
target_link_libraries(render_tests PRIVATE sylva_render sylva_turtle sylva_lsystem
    GTest::gtest_main)
gtest_discover_tests(render_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS render)
