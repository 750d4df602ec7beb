# One static library per paper stage, so a stage builds and tests with only
# the stages it reads. Each picks up the .cpp files of its folder.
function(wavequad_stage name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(NOT srcs)  # a stage still being written: headers only
    add_library(wavequad_${name} INTERFACE)
    target_include_directories(wavequad_${name} INTERFACE ${PROJECT_SOURCE_DIR})
    target_link_libraries(wavequad_${name} INTERFACE ${ARG_DEPS})
    return()
  endif()
  add_library(wavequad_${name} STATIC ${srcs})
  target_include_directories(wavequad_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(wavequad_${name} PRIVATE ${WAVEQUAD_WARNINGS})
  target_link_libraries(wavequad_${name} PUBLIC ${ARG_DEPS})
endfunction()

wavequad_stage(common DEPS wavequad_proto spdlog::spdlog Eigen3::Eigen Threads::Threads)
wavequad_stage(solve DEPS wavequad_common wavequad_suitesparse)
wavequad_stage(mesh DEPS wavequad_common OpenMeshCore draco::draco)
wavequad_stage(field DEPS wavequad_mesh wavequad_solve)
wavequad_stage(wave DEPS wavequad_field wavequad_solve)
wavequad_stage(msc DEPS wavequad_wave)
wavequad_stage(param DEPS wavequad_msc wavequad_solve)
wavequad_stage(quad DEPS wavequad_param)
wavequad_stage(report DEPS wavequad_quad PNG::PNG)

# The whole pipeline (core/pipeline.h).
add_library(wavequad_core STATIC ${CMAKE_CURRENT_SOURCE_DIR}/pipeline.cpp)
target_include_directories(wavequad_core PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(wavequad_core PRIVATE ${WAVEQUAD_WARNINGS})
target_link_libraries(wavequad_core PUBLIC wavequad_report)
# The report names the build that made it.
target_compile_definitions(wavequad_core PRIVATE WAVEQUAD_VERSION="${PROJECT_VERSION}")
