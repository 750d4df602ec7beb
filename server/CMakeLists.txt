# The gRPC service (issue: gRPC service). Sources other than main.cpp form
# wavequad_server_lib, which the service tests link.
file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER srcs EXCLUDE REGEX ".*/main\\.cpp$")
if(srcs)
  add_library(wavequad_server_lib STATIC ${srcs})
  target_compile_options(wavequad_server_lib PRIVATE ${WAVEQUAD_WARNINGS})
  target_include_directories(wavequad_server_lib PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(wavequad_server_lib PUBLIC wavequad_core wavequad_grpc gRPC::grpc++_reflection PkgConfig::HIREDIS)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
    add_executable(wavequad-server main.cpp)
    target_link_libraries(wavequad-server PRIVATE wavequad_server_lib)
  endif()
endif()
