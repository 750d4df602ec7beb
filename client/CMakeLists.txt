file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(wavequad ${srcs})
target_compile_options(wavequad PRIVATE ${WAVEQUAD_WARNINGS})
target_link_libraries(wavequad PRIVATE wavequad_core wavequad_grpc)
