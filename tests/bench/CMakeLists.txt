# Benchmarks print figures; they are not tests. Each bench_<name>.cpp is one
# binary; bench_service*.cpp and bench_queue*.cpp also link the server.
# bench_refine needs only the field stage (it times the mesh stage's
# refinement on the field's bounds), so it builds without the later stages.
find_package(benchmark CONFIG REQUIRED)
file(GLOB benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${benches})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE ${WAVEQUAD_WARNINGS})
  target_compile_definitions(${name} PRIVATE
    WAVEQUAD_SHARED_MESHES="${WAVEQUAD_SHARED_MESHES}"
    WAVEQUAD_TEST_DATA="${WAVEQUAD_TEST_DATA}"
    WAVEQUAD_BINARY_DIR="${PROJECT_BINARY_DIR}")
  if(name STREQUAL "bench_refine")
    target_link_libraries(${name} PRIVATE wavequad_field benchmark::benchmark)
  else()
    target_link_libraries(${name} PRIVATE wavequad_core benchmark::benchmark)
  endif()
  if(name MATCHES "^bench_(service|queue)" AND TARGET wavequad_server_lib)
    target_link_libraries(${name} PRIVATE wavequad_server_lib)
  endif()
endforeach()
