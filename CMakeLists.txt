cmake_minimum_required(VERSION 3.25)
project(sylva VERSION 0.1.0 LANGUAGES CXX)

# Sylva: procedural plant growth and animation. One static library per pipeline folder,
# linked as a chain (lsystem <- turtle <- animate, lsystem <- turtle <- render), and the
# `sylva` program on top.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SYLVA_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SYLVA_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(SYLVA_BUILD_STUDIO "Build the sylva program" ON)
option(SYLVA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SYLVA_FUZZ "Build the libFuzzer targets (clang only)" OFF)
set(SYLVA_CORPUS_DIR "${CMAKE_SOURCE_DIR}/../shared/corpus/vlab-cpfg" CACHE PATH
    "Folder of real cpfg models that the corpus tests read")

find_program(SYLVA_CCACHE ccache)
if(SYLVA_CCACHE)
    set(CMAKE_CXX_COMPILER_LAUNCHER "${SYLVA_CCACHE}")
endif()

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(SYLVA_SANITIZE)
    add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                        -fno-omit-frame-pointer -g)
    add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()

# ---- Fuzzing (build/CI infrastructure; see fuzz/ and scripts/fuzz.sh) ----------------------
# With SYLVA_FUZZ every target is instrumented for libFuzzer and built with ASan + UBSan; the
# fuzz targets themselves add -fsanitize=fuzzer (libFuzzer's main) in fuzz/CMakeLists.txt.
if(SYLVA_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
        message(FATAL_ERROR "SYLVA_FUZZ needs clang: configure with CC=clang CXX=clang++")
    endif()
    add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                        -fno-omit-frame-pointer -g)
    add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()
# ---- end of fuzzing block -------------------------------------------------------------------

# Headers are included from the repository root: #include "lsystem/grammar.h".
set(SYLVA_ROOT_INCLUDE "${CMAKE_CURRENT_SOURCE_DIR}")

find_package(Threads REQUIRED)
find_package(fmt REQUIRED)

add_subdirectory(lsystem)
add_subdirectory(turtle)
add_subdirectory(animate)
add_subdirectory(render)

if(SYLVA_BUILD_STUDIO)
    add_subdirectory(studio)
endif()

if(SYLVA_BUILD_TESTS)
    find_package(GTest REQUIRED)
    enable_testing()
    add_subdirectory(tests)
endif()

if(SYLVA_BUILD_BENCH)
    find_package(benchmark REQUIRED)
    add_subdirectory(bench)
endif()

if(SYLVA_FUZZ)
    add_subdirectory(fuzz)
endif()
