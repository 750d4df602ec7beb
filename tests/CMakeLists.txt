# One gtest binary per folder, linking the library of the stage it tests.
include(GoogleTest)
find_package(GTest CONFIG REQUIRED)

set(WAVEQUAD_SHARED_MESHES "${PROJECT_SOURCE_DIR}/../shared/meshes" CACHE PATH "The shared test meshes")
set(WAVEQUAD_TEST_DATA "${CMAKE_CURRENT_SOURCE_DIR}/data")

# The end-to-end acceptance suite (tests/pipeline: every shared mesh at 2000
# and 5000 quads) carries the label "acceptance"; tests/run.sh leaves it out
# until the chart stage passes it (run it with `ctest -L acceptance`).
function(wavequad_test_dir dir lib)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(NOT srcs)
    return()
  endif()
  add_executable(test_${dir} ${srcs})
  target_compile_options(test_${dir} PRIVATE ${WAVEQUAD_WARNINGS})
  target_include_directories(test_${dir} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(test_${dir} PRIVATE
    WAVEQUAD_SHARED_MESHES="${WAVEQUAD_SHARED_MESHES}"
    WAVEQUAD_TEST_DATA="${WAVEQUAD_TEST_DATA}"
    WAVEQUAD_BINARY_DIR="${PROJECT_BINARY_DIR}"
    WAVEQUAD_VERSION="${PROJECT_VERSION}")
  target_link_libraries(test_${dir} PRIVATE ${lib} GTest::gtest GTest::gtest_main)
  set(labels ${dir})
  if(dir STREQUAL "pipeline")
    set(labels acceptance)
  endif()
  gtest_discover_tests(test_${dir} DISCOVERY_TIMEOUT 120 PROPERTIES LABELS "${labels}" TIMEOUT 900)
endfunction()

wavequad_test_dir(solve wavequad_solve)
wavequad_test_dir(mesh wavequad_mesh)
wavequad_test_dir(field wavequad_field)
wavequad_test_dir(wave wavequad_wave)
wavequad_test_dir(msc wavequad_msc)
wavequad_test_dir(param wavequad_param)
wavequad_test_dir(quad wavequad_quad)
# The report tests include a recount of remesh()'s report, so they link the pipeline.
wavequad_test_dir(report wavequad_core)
wavequad_test_dir(pipeline wavequad_core)
if(TARGET wavequad_server_lib)
  wavequad_test_dir(service wavequad_server_lib)
  if(TARGET test_service)  # the service tests also run the server and CLI binaries
    add_dependencies(test_service wavequad-server wavequad)
  endif()
  wavequad_test_dir(queue wavequad_server_lib)
endif()
# The CLI tests run the built binaries.
wavequad_test_dir(cli wavequad_core)
if(TARGET test_cli)
  add_dependencies(test_cli wavequad)
endif()

if(WAVEQUAD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(WAVEQUAD_FUZZ AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()
