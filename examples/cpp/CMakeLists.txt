# Builds the C++ example against the dymesh static library.
#   cargo build --release -p dymesh-ffi          (makes target/release/libdymesh_ffi.a)
#   cmake -S examples/cpp -B target/example-cpp
#   cmake --build target/example-cpp
# DYMESH_ROOT points at the dymesh checkout (default: two levels up).
cmake_minimum_required(VERSION 3.16)
project(dymesh_example_cpp LANGUAGES CXX)

set(DYMESH_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." CACHE PATH "dymesh checkout")
set(DYMESH_LIBRARY "${DYMESH_ROOT}/target/release/libdymesh_ffi.a" CACHE FILEPATH
    "the dymesh static library (cargo build --release -p dymesh-ffi)")
if(NOT EXISTS "${DYMESH_LIBRARY}")
  message(FATAL_ERROR "${DYMESH_LIBRARY} not found: run `cargo build --release -p dymesh-ffi` first")
endif()

find_package(Threads REQUIRED)
add_library(dymesh STATIC IMPORTED)
set_target_properties(dymesh PROPERTIES
  IMPORTED_LOCATION "${DYMESH_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${DYMESH_ROOT}/include")
# What a Rust static library needs from the system on Linux.
target_link_libraries(dymesh INTERFACE Threads::Threads ${CMAKE_DL_LIBS} m)

add_executable(decode decode.cpp)
target_compile_features(decode PRIVATE cxx_std_17)
set_target_properties(decode PROPERTIES CXX_EXTENSIONS OFF)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(decode PRIVATE -Wall -Wextra -Wpedantic)
endif()
target_link_libraries(decode PRIVATE dymesh)
