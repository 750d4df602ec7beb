# libFuzzer targets (clang only): configure with -DWAVEQUAD_FUZZ=ON and
# CMAKE_CXX_FLAGS containing -fsanitize=fuzzer-no-link,address so the
# libraries are instrumented too; tests/fuzz/run.sh does all of this.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "WAVEQUAD_FUZZ needs clang; the fuzz targets are skipped")
  return()
endif()

foreach(target fuzz_read_off fuzz_read_obj fuzz_read_ply fuzz_read_stl fuzz_read_mesh fuzz_draco)
  add_executable(${target} ${CMAKE_CURRENT_SOURCE_DIR}/${target}.cpp)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${target} PRIVATE ${WAVEQUAD_WARNINGS} -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address)
  target_link_libraries(${target} PRIVATE wavequad_mesh)
endforeach()

add_executable(fuzz_make_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.cpp)
target_link_options(fuzz_make_seeds PRIVATE -fsanitize=address)
target_link_libraries(fuzz_make_seeds PRIVATE wavequad_mesh)
