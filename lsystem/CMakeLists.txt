add_library(sylva_lsystem STATIC
    diagnostic.cpp
    source.cpp
    expr.cpp
    parse.cpp
    context.cpp
    derive.cpp
    text.cpp
    lstring.cpp
)
target_include_directories(sylva_lsystem PUBLIC ${SYLVA_ROOT_INCLUDE})
target_link_libraries(sylva_lsystem PRIVATE fmt::fmt Threads::Threads)
