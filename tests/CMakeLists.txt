# Debian's Catch2 v2 (catch2): the header and catch_discover_tests.
find_package(Catch2 REQUIRED)
include(Catch)

# Catch2's implementation is seconds of code generation and no test time:
# built once, without optimisation, for the three test programs (each test
# file includes only the header; catch_runner.cpp also has their main).
add_library(catch_runner OBJECT catch_runner.cpp)
target_link_libraries(catch_runner PUBLIC Catch2::Catch2)
target_compile_options(catch_runner PRIVATE -O0)

add_executable(pbrtfilm_tests test_filters.cpp test_film.cpp test_reader.cpp test_pipeline.cpp test_stress.cpp test_merge.cpp test_synth.cpp test_scene.cpp test_exact.cpp test_replay.cpp test_explain.cpp test_verdict.cpp test_compress.cpp)
target_link_libraries(pbrtfilm_tests PRIVATE pbrtfilm_core PkgConfig::OIIO catch_runner)
add_dependencies(pbrtfilm_tests pbrtfilm_oiio)
target_compile_options(pbrtfilm_tests PRIVATE ${PBRTFILM_WARNINGS})
target_compile_definitions(pbrtfilm_tests PRIVATE
  PBRTFILM_SHARED_DATA="${PBRTFILM_SHARED_DATA}"
  PBRTFILM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# One CTest entry per Catch2 test case, listed from the built binary after
# each build (Catch2 v2's catch_discover_tests): unit.GROUP.TEST CASE NAME,
# labelled GROUP, the first of these tags the test case carries, so each test
# case is one entry. A group whose test cases all carry the tag of a group
# before it would be empty (a "contains no tests" warning at build time):
# hence invalid before film. scripts/sanitize.sh picks the threaded groups by name
# (-R '^unit\.(film|pipeline|...)\.'); `ctest -L GROUP` picks one group.
# unit.other runs the test cases that carry none of these tags (none today).
# A test case name must not contain ';' (a CMake list separator) nor start
# with '-' (Catch would read it as an option).
set(_unit_groups filters invalid film reader pipeline output stress merge synth scene exact replay explain verdict)
set(_unit_earlier "")  # Catch2 test spec: none of the tags of the groups before
foreach(group ${_unit_groups})
  catch_discover_tests(pbrtfilm_tests
    TEST_SPEC "[${group}]${_unit_earlier}"
    TEST_PREFIX "unit.${group}."
    TEST_LIST pbrtfilm_tests_${group}
    PROPERTIES LABELS ${group})
  string(APPEND _unit_earlier "~[${group}]")
endforeach()
add_test(NAME unit.other COMMAND pbrtfilm_tests "${_unit_earlier}")
set_tests_properties(unit.other PROPERTIES LABELS other)

# The public API, linked as a renderer links it (the shared library only).
add_executable(pbrtfilm_api_tests test_api.cpp)
target_link_libraries(pbrtfilm_api_tests PRIVATE pbrtfilm::pbrtfilm Threads::Threads catch_runner)
target_compile_options(pbrtfilm_api_tests PRIVATE ${PBRTFILM_WARNINGS})
add_test(NAME api COMMAND pbrtfilm_api_tests)
set_tests_properties(api PROPERTIES ENVIRONMENT "PBRTFILM=$<TARGET_FILE:pbrtfilm>")

# The Python module (python/): Debian's python3, which sees python3-numpy.
find_program(PBRTFILM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(PBRTFILM_PYTHON3)
  add_test(NAME python COMMAND ${PBRTFILM_PYTHON3} -m unittest discover -s tests
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}/python)
  set_tests_properties(python PROPERTIES ENVIRONMENT "PBRTFILM=$<TARGET_FILE:pbrtfilm>")
endif()

# Parity with the images pbrt-v3 itself wrote (shared/data/pbrt-v3). Exits 4
# (reported as skipped, loudly) only when that folder is absent.
add_executable(pbrtfilm_parity test_parity.cpp)
target_link_libraries(pbrtfilm_parity PRIVATE pbrtfilm_core PkgConfig::OIIO catch_runner)
target_compile_options(pbrtfilm_parity PRIVATE ${PBRTFILM_WARNINGS})
target_compile_definitions(pbrtfilm_parity PRIVATE PBRTFILM_SHARED_DATA="${PBRTFILM_SHARED_DATA}"
  PBRTFILM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_test(NAME parity.pbrt_v3 COMMAND pbrtfilm_parity)
set_tests_properties(parity.pbrt_v3 PROPERTIES SKIP_RETURN_CODE 4)

# CLI tests: exit codes, messages, README usage lines.
add_test(NAME cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:pbrtfilm> ${CMAKE_SOURCE_DIR})
# --spp and the half buffers (docs/ERROR_ESTIMATE.md): against records picked in Python;
# the error estimate within 1.5x of the true error on the synth scenes
if(PBRTFILM_PYTHON3)
  add_test(NAME spp_half COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/spp_half_test.sh $<TARGET_FILE:pbrtfilm> ${CMAKE_SOURCE_DIR})
  set_tests_properties(spp_half PROPERTIES ENVIRONMENT "PBRTFILM_PYTHON3=${PBRTFILM_PYTHON3}")
  add_test(NAME error_estimate COMMAND ${PBRTFILM_PYTHON3} ${CMAKE_SOURCE_DIR}/scripts/bench_error_estimate.py
           --res 32 --check 1.5 $<TARGET_FILE:pbrtfilm>)
  # a measurement (its code paths are spp_half's): the sanitizer stages leave it out (-LE statistics)
  set_tests_properties(error_estimate PROPERTIES LABELS statistics)
endif()
add_test(NAME settings COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/settings_test.sh $<TARGET_FILE:pbrtfilm> ${CMAKE_SOURCE_DIR})
add_test(NAME readme_usage COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/readme_usage.sh $<TARGET_FILE:pbrtfilm> ${CMAKE_SOURCE_DIR})
# Every example of every subcommand's --help footer runs.
add_test(NAME help_examples COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/help_examples.sh $<TARGET_FILE:pbrtfilm> ${CMAKE_SOURCE_DIR})
# The docs stand alone: README.md's and docs/*.md's relative links resolve inside the repository.
# The include rules of src/'s layers (scripts/check_layers.py), and that the checker finds broken ones.
add_test(NAME layers COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layers_test.sh ${CMAKE_SOURCE_DIR})
add_test(NAME doc_links COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/doc_links.sh ${CMAKE_SOURCE_DIR})

# Compressed dumps: gzip/zstd streams and kind-3 blocks give the raw dump's
# image bit for bit; truncation and corruption are one-line errors.
add_test(NAME compress COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/compress_test.sh $<TARGET_FILE:pbrtfilm> ${CMAKE_SOURCE_DIR})
# pbrtfilm bench: rows, errors, outputs and refusals (small dumps; no timing asserted).
add_test(NAME bench COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench_test.sh $<TARGET_FILE:pbrtfilm> ${CMAKE_SOURCE_DIR})

# The multi-machine recipe, run locally through GNU parallel.
add_test(NAME farm_parallel COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/farm_test.sh $<TARGET_FILE:pbrtfilm> ${CMAKE_SOURCE_DIR})

# Full disks, a full or closed stdout, signals, up-front path/option/memory
# checks, non-finite pixels, compare on NaN (tests/robustness_test.sh).
add_test(NAME robustness COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/robustness_test.sh $<TARGET_FILE:pbrtfilm> ${CMAKE_SOURCE_DIR})

# The installed tool (cmake --install into a temporary prefix): PNG and compare
# from the prefix and a copy of it, man page, completion, pkg-config, the CMake
# package with examples/minimal-renderer, the Python module.
# (Not in a sanitizer build: a program built without the sanitizer cannot load
# a sanitized libpbrtfilm.so.)
if(NOT PBRTFILM_SANITIZE)
  add_test(NAME install COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
endif()

# The longest tests first (CTest starts the costliest first; a clean clone has
# no timings of its own yet): their seconds under ASan, the slowest stage, so
# that `ctest -j` never ends on one long test while the other cores wait.
foreach(_cost spp_half:135 cli:66 compress:56 robustness:37 error_estimate:33 install:28 python:22
              readme_usage:20 help_examples:19 parity.pbrt_v3:8)
  string(REPLACE ":" ";" _cost "${_cost}")
  list(GET _cost 0 _name)
  list(GET _cost 1 _seconds)
  if(TEST ${_name})
    set_tests_properties(${_name} PROPERTIES COST ${_seconds})
  endif()
endforeach()
