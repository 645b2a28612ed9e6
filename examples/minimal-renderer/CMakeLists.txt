# A standalone renderer that writes pbrtfilm sample dumps through the installed
# public API:
#   cmake -S examples/minimal-renderer -B build-example -DCMAKE_PREFIX_PATH=<pbrtfilm prefix>
#   cmake --build build-example && build-example/minimal-renderer out.bin
cmake_minimum_required(VERSION 3.18)
project(minimal_renderer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(pbrtfilm 0.1 CONFIG REQUIRED)
find_package(Threads REQUIRED)
add_executable(minimal-renderer main.cpp)
target_link_libraries(minimal-renderer PRIVATE pbrtfilm::pbrtfilm Threads::Threads)
# Run from the build folder without LD_LIBRARY_PATH.
set_target_properties(minimal-renderer PROPERTIES BUILD_RPATH "$<TARGET_FILE_DIR:pbrtfilm::pbrtfilm>")
