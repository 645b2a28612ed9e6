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
# Line tables are all a sanitizer's report needs (file:line in each frame);
# full debug information made the sanitizer builds three times as long.
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set(PBRTFILM_LINE_TABLES -gline-tables-only)
else()
  set(PBRTFILM_LINE_TABLES -g1)
endif()
if(PBRTFILM_SANITIZE)
  add_compile_options(-fsanitize=${PBRTFILM_SANITIZE} -fno-omit-frame-pointer ${PBRTFILM_LINE_TABLES})
  add_link_options(-fsanitize=${PBRTFILM_SANITIZE})
endif()

include(GNUInstallDirs)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
# Compressed dumps (src/dump/compress.h): Debian's libzstd-dev and zlib1g-dev.
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
find_package(ZLIB REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

configure_file(src/api/version.h.in ${CMAKE_BINARY_DIR}/generated/pbrtfilm/version.h @ONLY)

add_library(pbrtfilm_core STATIC
  # base/: errors, geometry, threads, memory, checked output files
  src/base/color.cpp
  src/base/errors.cpp
  src/base/memory_budget.cpp
  src/base/output_file.cpp
  # filter/: pbrt-v3's filters and their tables
  src/filter/filter_table.cpp
  src/filter/filters.cpp
  # scene/: pbrt-v3/v4 scene files
  src/scene/pbrt_scene.cpp
  # dump/: reading and writing dumps
  src/dump/compress.cpp
  src/dump/dump_settings.cpp
  src/dump/dump_writer.cpp
  src/dump/sample_reader.cpp
  src/dump/sample_reader_json.cpp
  src/dump/samples.cpp
  src/dump/validity.cpp
  # film/: the film, its tiles and kernel
  src/film/accumulate_kernel.cpp
  src/film/accumulate_kernel_avx2.cpp
  src/film/accumulate_kernel_portable.cpp
  src/film/engine_options.cpp
  src/film/film.cpp
  src/film/tile_scheduler.cpp
  # image/: developing, writing, reading and comparing images; partial films
  src/image/compare.cpp
  src/image/compare_verdict.cpp
  src/image/develop.cpp
  src/image/display_transform.cpp
  src/image/image_info.cpp
  src/image/image_writer.cpp
  src/image/partial.cpp
  src/image/read_image.cpp
  src/image/reference_error.cpp
  src/image/verdict.cpp
  src/image/write_exr.cpp
  src/image/write_oiio.cpp
  src/image/write_pfm.cpp
  # pipeline/: a reconstruction run and its reports
  src/pipeline/chunk_feed.cpp
  src/pipeline/film_output.cpp
  src/pipeline/reconstruct.cpp
  src/pipeline/reconstruct_options.cpp
  src/pipeline/replay.cpp
  src/pipeline/report.cpp
  src/pipeline/run.cpp
  src/pipeline/sample_select.cpp
  src/pipeline/settings_resolve.cpp
  # tools/: the commands built on the pipeline
  src/tools/annotate.cpp
  src/tools/bench.cpp
  src/tools/explain.cpp
  src/tools/info.cpp
  src/tools/shard_split.cpp
  src/tools/synth.cpp
)
target_include_directories(pbrtfilm_core PUBLIC src include ${CMAKE_BINARY_DIR}/generated)
# Position-independent, so the shared library of the public API can hold it.
set_target_properties(pbrtfilm_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(pbrtfilm_core PRIVATE ${PBRTFILM_WARNINGS})
target_link_libraries(pbrtfilm_core PUBLIC OpenEXR::OpenEXR
  nlohmann_json::nlohmann_json Threads::Threads ${CMAKE_DL_LIBS} PkgConfig::ZSTD ZLIB::ZLIB)

# OpenImageIO, loaded with dlopen only for PNG/TIFF/HDR output (src/image/oiio_module.h).
add_library(pbrtfilm_oiio MODULE src/image/oiio_module.cpp)
target_include_directories(pbrtfilm_oiio PRIVATE src)
target_compile_options(pbrtfilm_oiio PRIVATE ${PBRTFILM_WARNINGS})
target_link_libraries(pbrtfilm_oiio PRIVATE PkgConfig::OIIO nlohmann_json::nlohmann_json)
set_target_properties(pbrtfilm_oiio PROPERTIES PREFIX "lib" OUTPUT_NAME pbrtfilm_oiio
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
if(PBRTFILM_NATIVE_KERNELS AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_compile_definitions(pbrtfilm_core PRIVATE PBRTFILM_HAVE_AVX2_KERNEL=1)
endif()

# The public API (include/pbrtfilm/): libpbrtfilm.so, exporting only the API's
# symbols (the core it holds is hidden, so it cannot clash with a renderer's).
add_library(pbrtfilm_lib SHARED src/api/api.cpp)
add_library(pbrtfilm::pbrtfilm ALIAS pbrtfilm_lib)
target_compile_definitions(pbrtfilm_lib PRIVATE PBRTFILM_BUILDING_LIBRARY=1)
target_compile_options(pbrtfilm_lib PRIVATE ${PBRTFILM_WARNINGS})
target_include_directories(pbrtfilm_lib PUBLIC
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pbrtfilm_lib PRIVATE pbrtfilm_core)
target_link_options(pbrtfilm_lib PRIVATE -Wl,--exclude-libs,ALL)
# (clang's sanitizer runtimes live in the executable that loads the library)
if(NOT (PBRTFILM_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang"))
  target_link_options(pbrtfilm_lib PRIVATE -Wl,--no-undefined)
endif()
# The public headers need C++17: a consumer of the exported target gets it.
target_compile_features(pbrtfilm_lib INTERFACE cxx_std_17)
set_target_properties(pbrtfilm_lib PROPERTIES OUTPUT_NAME pbrtfilm EXPORT_NAME pbrtfilm
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
add_dependencies(pbrtfilm_lib pbrtfilm_oiio)

# The CLI: main.cpp's table of subcommands, one file each (apps/cli/commands.h).
add_executable(pbrtfilm apps/cli/main.cpp apps/cli/options.cpp apps/cli/help.cpp apps/cli/film_args.cpp
  apps/cli/reconstruct.cpp apps/cli/compare.cpp apps/cli/info.cpp apps/cli/merge.cpp apps/cli/split.cpp
  apps/cli/synth.cpp apps/cli/explain.cpp apps/cli/annotate.cpp apps/cli/compress.cpp apps/cli/bench.cpp
  apps/docgen.cpp)
target_include_directories(pbrtfilm PRIVATE apps)
target_compile_options(pbrtfilm PRIVATE ${PBRTFILM_WARNINGS})
target_link_libraries(pbrtfilm PRIVATE pbrtfilm_core CLI11::CLI11)
# The command line only parses options and prints (the work is in the
# library): no time is spent there, while CLI11, header-only, costs seconds of
# code generation in each of its files, so they build at -O1. Not -O0: the
# templates the CLI's files share with the library (std::vector of the film's
# types...) are weak symbols, and the linker keeps the first copy it sees, the
# CLI's: at -O0 the library's hot loops called unoptimised copies (the pbrt-v3
# replay ran 10% slower; bench/NOTES.md, "The CLI's optimisation level").
target_compile_options(pbrtfilm PRIVATE -O1)
add_dependencies(pbrtfilm pbrtfilm_oiio)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

add_executable(kernel_bench bench/kernel_bench.cpp)
target_link_libraries(kernel_bench PRIVATE pbrtfilm_core)
target_compile_options(kernel_bench PRIVATE ${PBRTFILM_WARNINGS})

# libFuzzer targets (clang): CXX=clang++ cmake -B build-fuzz -DPBRTFILM_FUZZ=ON
if(PBRTFILM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PBRTFILM_FUZZ needs clang (CXX=clang++)")
  endif()
  target_compile_options(pbrtfilm_core PRIVATE -fsanitize=address,undefined ${PBRTFILM_LINE_TABLES})
  # libFuzzer's coverage on the code the targets run (the dump reader, the
  # filters, the film and its kernel, developing, partial films), none on the
  # rest: the ASan build that CI also fuzzes with (scripts/sanitize.sh) runs
  # its other code (synth, bench, explain, the pipeline's reports) at full speed.
  get_target_property(_core_sources pbrtfilm_core SOURCES)
  list(FILTER _core_sources INCLUDE REGEX "^src/(base|filter|dump|film)/|^src/image/(develop|partial)\\.cpp$")
  set_property(SOURCE ${_core_sources} APPEND PROPERTY COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
  foreach(kind binary json)
    add_executable(fuzz_${kind} tests/fuzz/fuzz_reader.cpp)
    target_compile_options(fuzz_${kind} PRIVATE -fsanitize=fuzzer,address,undefined ${PBRTFILM_LINE_TABLES})
    target_link_libraries(fuzz_${kind} PRIVATE pbrtfilm_core)
    target_compile_options(fuzz_${kind} PRIVATE ${PBRTFILM_WARNINGS})
    target_link_options(fuzz_${kind} PRIVATE -fsanitize=fuzzer,address,undefined)
  endforeach()
  target_compile_definitions(fuzz_json PRIVATE PBRTFILM_FUZZ_JSON=1)
  add_executable(fuzz_merge tests/fuzz/fuzz_merge.cpp)
  target_compile_options(fuzz_merge PRIVATE -fsanitize=fuzzer,address,undefined ${PBRTFILM_LINE_TABLES})
  target_link_libraries(fuzz_merge PRIVATE pbrtfilm_core)
  target_compile_options(fuzz_merge PRIVATE ${PBRTFILM_WARNINGS})
  target_link_options(fuzz_merge PRIVATE -fsanitize=fuzzer,address,undefined)
endif()

# ---- install: cmake --install BUILD --prefix P ----
# The OpenImageIO module goes to LIBDIR/pbrtfilm, where both the binary
# (BINDIR/../LIBDIR/pbrtfilm) and libpbrtfilm.so (LIBDIR/pbrtfilm) look.
file(RELATIVE_PATH _pbrtfilm_module_rel "/p/${CMAKE_INSTALL_BINDIR}" "/p/${CMAKE_INSTALL_LIBDIR}/pbrtfilm")
target_compile_definitions(pbrtfilm_core PRIVATE PBRTFILM_MODULE_FROM_BINDIR="${_pbrtfilm_module_rel}")
install(TARGETS pbrtfilm RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS pbrtfilm_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/pbrtfilm)
install(TARGETS pbrtfilm_lib EXPORT pbrtfilmTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/pbrtfilm DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_BINARY_DIR}/generated/pbrtfilm/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pbrtfilm)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/pbrtfilmConfig.cmake.in ${CMAKE_BINARY_DIR}/pbrtfilmConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pbrtfilm PATH_VARS CMAKE_INSTALL_BINDIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/pbrtfilmConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(EXPORT pbrtfilmTargets NAMESPACE pbrtfilm:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pbrtfilm)
install(FILES ${CMAKE_BINARY_DIR}/pbrtfilmConfig.cmake ${CMAKE_BINARY_DIR}/pbrtfilmConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pbrtfilm)
# pbrtfilm.pc with the prefix of the install (cmake --install --prefix P rewrites it), and an rpath
# to its libdir unless that is /usr or /usr/local.
install(CODE "
  set(CMAKE_INSTALL_PREFIX \"\${CMAKE_INSTALL_PREFIX}\")
  set(CMAKE_INSTALL_LIBDIR \"${CMAKE_INSTALL_LIBDIR}\")
  set(CMAKE_INSTALL_INCLUDEDIR \"${CMAKE_INSTALL_INCLUDEDIR}\")
  set(PROJECT_VERSION \"${PROJECT_VERSION}\")
  set(PBRTFILM_PC_RPATH \"-Wl,-rpath,\\\${libdir} \")
  if(CMAKE_INSTALL_PREFIX MATCHES \"^/usr/?$\" OR CMAKE_INSTALL_PREFIX MATCHES \"^/usr/local/?$\")
    set(PBRTFILM_PC_RPATH \"\")  # the loader's own search path
  endif()
  configure_file(\"${CMAKE_SOURCE_DIR}/cmake/pbrtfilm.pc.in\" \"${CMAKE_BINARY_DIR}/install-pc/pbrtfilm.pc\" @ONLY)
  file(INSTALL \"${CMAKE_BINARY_DIR}/install-pc/pbrtfilm.pc\"
       DESTINATION \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/pkgconfig\")")
# The man page and the bash completion, generated from the CLI's definitions.
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/pbrtfilm.1 ${CMAKE_BINARY_DIR}/pbrtfilm.bash-completion
  COMMAND pbrtfilm help --man > ${CMAKE_BINARY_DIR}/pbrtfilm.1
  COMMAND pbrtfilm help --bash-completion > ${CMAKE_BINARY_DIR}/pbrtfilm.bash-completion
  DEPENDS pbrtfilm COMMENT "Generating the man page and the bash completion")
add_custom_target(pbrtfilm_docs ALL DEPENDS ${CMAKE_BINARY_DIR}/pbrtfilm.1 ${CMAKE_BINARY_DIR}/pbrtfilm.bash-completion)
install(FILES ${CMAKE_BINARY_DIR}/pbrtfilm.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES ${CMAKE_BINARY_DIR}/pbrtfilm.bash-completion DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
  RENAME pbrtfilm)
# The Python module (pure Python on numpy), where Debian's python3 looks.
set(PBRTFILM_PYTHON_DIR "lib/python3/dist-packages" CACHE STRING "Install folder of the Python module, under the prefix")
install(DIRECTORY python/pbrtfilm DESTINATION ${PBRTFILM_PYTHON_DIR} PATTERN "__pycache__" EXCLUDE)
# The README, the license, and what the README links to (docs/, bench/ notes,
# the Python module's README, the example renderer), at the same relative
# paths, so that every link of the installed README resolves.
install(FILES README.md LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR})
file(GLOB _pbrtfilm_docs ${CMAKE_SOURCE_DIR}/docs/*.md)
install(FILES ${_pbrtfilm_docs} DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)
file(GLOB _pbrtfilm_bench_docs ${CMAKE_SOURCE_DIR}/bench/*.md ${CMAKE_SOURCE_DIR}/bench/*.png)
install(FILES ${_pbrtfilm_bench_docs} DESTINATION ${CMAKE_INSTALL_DOCDIR}/bench)
install(FILES python/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR}/python)
install(DIRECTORY examples/minimal-renderer DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)

# ---- cpack -G DEB (in the build folder) ----
set(CPACK_PACKAGE_NAME pbrtfilm)
set(CPACK_PACKAGE_VENDOR "pbrtfilm")
set(CPACK_PACKAGE_CONTACT "pbrtfilm maintainers <pbrtfilm@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Reconstructs images from renderer sample dumps, exactly as pbrt-v3's film")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # the libraries' packages, from dpkg-shlibdeps
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3, python3-numpy")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "python3-openimageio")
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "Reconstructs images from renderer sample dumps, exactly as pbrt-v3's film
A renderer records every camera sample its film receives; pbrtfilm turns such a
dump into the image pbrt-v3's film would have written (EXR, PNG, PFM, TIFF,
HDR), re-filters it after the render, merges partial films exactly and
reports bad samples. Includes libpbrtfilm (a dump writer for renderers and
the film in process), its CMake package and pkg-config file, and a Python
module.")
# Debian's layout in the package only: the man page gzip -9n compressed and
# share/doc/pbrtfilm/copyright in the machine-readable format (a plain
# cmake --install keeps the man page plain and the LICENSE).
configure_file(cmake/deb_prebuild.cmake.in ${CMAKE_BINARY_DIR}/deb_prebuild.cmake @ONLY)
set(CPACK_PRE_BUILD_SCRIPTS ${CMAKE_BINARY_DIR}/deb_prebuild.cmake)
include(CPack)
