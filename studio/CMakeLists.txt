find_package(CLI11 REQUIRED)

add_executable(sylva
    main.cpp
    expand_command.cpp
    mesh_command.cpp
    memory.cpp
    grammar_input.cpp
)
target_link_libraries(sylva PRIVATE sylva_lsystem sylva_turtle CLI11::CLI11 fmt::fmt)
