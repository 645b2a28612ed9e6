cmake_minimum_required(VERSION 3.18)
project(pbrtfilm VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(PBRTFILM_WERROR "Treat warnings as errors" OFF)
set(PBRTFILM_SANITIZE "" CACHE STRING "Build with -fsanitize=<value> (e.g. address,undefined or thread)")
option(PBRTFILM_NATIVE_KERNELS "Compile the AVX2 splat kernel (chosen at run time by CPU dispatch)" ON)
option(PBRTFILM_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
# The pbrt-v3 reference cases: the shared folder when it is there, else the
# copy in tests/data (so a clone on its own still runs the parity test).
if(EXISTS "${CMAKE_SOURCE_DIR}/../shared/data/pbrt-v3/manifest.json")
  set(_pbrtfilm_data "${CMAKE_SOURCE_DIR}/../shared/data")
else()
  set(_pbrtfilm_data "${CMAKE_SOURCE_DIR}/tests/data")
endif()
set(PBRTFILM_SHARED_DATA "${_pbrtfilm_data}" CACHE PATH
    "Folder holding the pbrt-v3 reference cases (pbrt-v3/manifest.json)")

# Warnings: -Wall -Wextra for the usual suspects, -Wshadow because the film code
# has many similarly named bounds, -Wconversion is off (float<->int casts are
# deliberate and follow pbrt-v3 exactly).
set(PBRTFILM_WARNINGS -Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wpedantic)
if(PBRTFILM_WERROR)
  list(APPEND PBRTFILM_WARNINGS -Werror)
endif()
# Bit-reproducible arithmetic: no contraction into FMA, so the portable and the
# AVX2 kernels (and every machine) give the same bits.
add_compile_options(-ffp-contract=off)
if(PBRTFILM_SANITIZE)
  add_compile_options(-fsanitize=${PBRTFILM_SANITIZE} -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${PBRTFILM_SANITIZE})
endif()

find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(OpenEXR REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

configure_file(src/version.h.in ${CMAKE_BINARY_DIR}/generated/pbrtfilm/version.h @ONLY)

add_library(pbrtfilm_core STATIC
  src/color.cpp
  src/errors.cpp
  src/filters.cpp
  src/filter_table.cpp
  src/sample_reader.cpp
  src/sample_reader_json.cpp
  src/film.cpp
  src/samples.cpp
  src/splat_kernel.cpp
  src/tile_scheduler.cpp
  src/image_writer.cpp
  src/reconstruct.cpp
  src/info.cpp
  src/partial.cpp
  src/dump_writer.cpp
  src/synth.cpp
  src/output_file.cpp
  src/memory_budget.cpp
  src/pbrt_scene.cpp
)
target_include_directories(pbrtfilm_core PUBLIC src ${CMAKE_BINARY_DIR}/generated)
target_compile_options(pbrtfilm_core PRIVATE ${PBRTFILM_WARNINGS})
target_link_libraries(pbrtfilm_core PUBLIC OpenEXR::OpenEXR
  nlohmann_json::nlohmann_json Threads::Threads ${CMAKE_DL_LIBS})

# OpenImageIO, loaded with dlopen only for PNG/TIFF/HDR output (src/oiio_module.h).
add_library(pbrtfilm_oiio MODULE src/oiio_module.cpp)
target_include_directories(pbrtfilm_oiio PRIVATE src)
target_compile_options(pbrtfilm_oiio PRIVATE ${PBRTFILM_WARNINGS})
target_link_libraries(pbrtfilm_oiio PRIVATE PkgConfig::OIIO nlohmann_json::nlohmann_json)
set_target_properties(pbrtfilm_oiio PROPERTIES PREFIX "lib" OUTPUT_NAME pbrtfilm_oiio
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
if(PBRTFILM_NATIVE_KERNELS AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_compile_definitions(pbrtfilm_core PRIVATE PBRTFILM_HAVE_AVX2_KERNEL=1)
endif()

add_executable(pbrtfilm apps/pbrtfilm.cpp)
target_compile_options(pbrtfilm PRIVATE ${PBRTFILM_WARNINGS})
target_link_libraries(pbrtfilm PRIVATE pbrtfilm_core CLI11::CLI11)
add_dependencies(pbrtfilm pbrtfilm_oiio)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

add_executable(kernel_bench bench/kernel_bench.cpp)
target_link_libraries(kernel_bench PRIVATE pbrtfilm_core)

# libFuzzer targets (clang): CXX=clang++ cmake -B build-fuzz -DPBRTFILM_FUZZ=ON
if(PBRTFILM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PBRTFILM_FUZZ needs clang (CXX=clang++)")
  endif()
  target_compile_options(pbrtfilm_core PRIVATE -fsanitize=fuzzer-no-link,address,undefined -g)
  foreach(kind binary json)
    add_executable(fuzz_${kind} tests/fuzz/fuzz_reader.cpp)
    target_compile_options(fuzz_${kind} PRIVATE -fsanitize=fuzzer,address,undefined -g)
    target_link_libraries(fuzz_${kind} PRIVATE pbrtfilm_core)
    target_link_options(fuzz_${kind} PRIVATE -fsanitize=fuzzer,address,undefined)
  endforeach()
  target_compile_definitions(fuzz_json PRIVATE PBRTFILM_FUZZ_JSON=1)
  add_executable(fuzz_merge tests/fuzz/fuzz_merge.cpp)
  target_compile_options(fuzz_merge PRIVATE -fsanitize=fuzzer,address,undefined -g)
  target_link_libraries(fuzz_merge PRIVATE pbrtfilm_core)
  target_link_options(fuzz_merge PRIVATE -fsanitize=fuzzer,address,undefined)
endif()
