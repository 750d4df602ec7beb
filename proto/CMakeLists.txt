# Message code for every .proto (core links this, without gRPC) and the gRPC
# service code for remesher.proto (server and client link that).
file(GLOB WAVEQUAD_PROTOS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/wavequad/v1/*.proto)
set(PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR})
get_target_property(GRPC_CPP_PLUGIN gRPC::grpc_cpp_plugin LOCATION)

set(MSG_SRCS)
set(GRPC_SRCS)
foreach(proto ${WAVEQUAD_PROTOS})
  get_filename_component(name ${proto} NAME_WE)
  set(base ${PROTO_OUT}/wavequad/v1/${name})
  add_custom_command(
    OUTPUT ${base}.pb.cc ${base}.pb.h
    COMMAND protobuf::protoc --cpp_out=${PROTO_OUT} -I ${CMAKE_CURRENT_SOURCE_DIR} ${proto}
    DEPENDS ${proto} ${WAVEQUAD_PROTOS}
    COMMENT "protoc ${name}.proto")
  list(APPEND MSG_SRCS ${base}.pb.cc)
  if(name STREQUAL "remesher")
    add_custom_command(
      OUTPUT ${base}.grpc.pb.cc ${base}.grpc.pb.h
      COMMAND protobuf::protoc --grpc_out=${PROTO_OUT} --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
              -I ${CMAKE_CURRENT_SOURCE_DIR} ${proto}
      DEPENDS ${proto}
      COMMENT "grpc ${name}.proto")
    list(APPEND GRPC_SRCS ${base}.grpc.pb.cc)
  endif()
endforeach()

add_library(wavequad_proto STATIC ${MSG_SRCS})
target_include_directories(wavequad_proto PUBLIC ${PROTO_OUT})
target_link_libraries(wavequad_proto PUBLIC protobuf::libprotobuf)

add_library(wavequad_grpc STATIC ${GRPC_SRCS})
target_link_libraries(wavequad_grpc PUBLIC wavequad_proto gRPC::grpc++)
