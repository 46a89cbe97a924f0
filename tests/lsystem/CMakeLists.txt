add_executable(lsystem_tests
    expr_test.cpp
    parse_test.cpp
    errors_test.cpp
    abop_test.cpp
    derive_test.cpp
    text_test.cpp
    regression_test.cpp
    limits_test.cpp
)
target_link_libraries(lsystem_tests PRIVATE sylva_lsystem GTest::gtest_main)
target_compile_definitions(lsystem_tests PRIVATE
    SYLVA_EXAMPLES_DIR="${CMAKE_SOURCE_DIR}/examples"
    SYLVA_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(lsystem_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS lsystem)
