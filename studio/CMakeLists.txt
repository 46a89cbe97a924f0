find_package(CLI11 REQUIRED)

add_executable(sylva
    main.cpp
    expand_command.cpp
    memory.cpp
)
target_link_libraries(sylva PRIVATE sylva_lsystem CLI11::CLI11 fmt::fmt)
