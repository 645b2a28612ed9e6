add_executable(pbrtfilm_tests test_main.cpp test_filters.cpp test_film.cpp test_reader.cpp test_pipeline.cpp test_stress.cpp test_merge.cpp test_synth.cpp test_scene.cpp)
target_link_libraries(pbrtfilm_tests PRIVATE pbrtfilm_core PkgConfig::OIIO)
add_dependencies(pbrtfilm_tests pbrtfilm_oiio)
target_compile_options(pbrtfilm_tests PRIVATE ${PBRTFILM_WARNINGS})
target_compile_definitions(pbrtfilm_tests PRIVATE
  PBRTFILM_SHARED_DATA="${PBRTFILM_SHARED_DATA}"
  PBRTFILM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# One CTest entry per Catch2 tag group keeps failures easy to read.
foreach(tag filters film reader pipeline invalid output stress merge synth scene)
  add_test(NAME unit.${tag} COMMAND pbrtfilm_tests "[${tag}]")
endforeach()

# Parity with the images pbrt-v3 itself wrote (shared/data/pbrt-v3). Exits 4
# (reported as skipped, loudly) only when that folder is absent.
add_executable(pbrtfilm_parity test_parity.cpp)
target_link_libraries(pbrtfilm_parity PRIVATE pbrtfilm_core PkgConfig::OIIO)
target_compile_definitions(pbrtfilm_parity PRIVATE PBRTFILM_SHARED_DATA="${PBRTFILM_SHARED_DATA}")
add_test(NAME parity.pbrt_v3 COMMAND pbrtfilm_parity)
set_tests_properties(parity.pbrt_v3 PROPERTIES SKIP_RETURN_CODE 4)

# CLI tests: exit codes, messages, README usage lines.
add_test(NAME cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:pbrtfilm> ${CMAKE_SOURCE_DIR})
add_test(NAME readme_usage COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/readme_usage.sh $<TARGET_FILE:pbrtfilm> ${CMAKE_SOURCE_DIR})

# The multi-machine recipe, run locally through GNU parallel.
add_test(NAME farm_parallel COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/farm_test.sh $<TARGET_FILE:pbrtfilm> ${CMAKE_SOURCE_DIR})

# Full disks, a full or closed stdout, signals, up-front path/option/memory
# checks, non-finite pixels, compare on NaN (tests/robustness_test.sh).
add_test(NAME robustness COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/robustness_test.sh $<TARGET_FILE:pbrtfilm> ${CMAKE_SOURCE_DIR})
