# stylemotion_proto: generated C++ messages and gRPC stubs of proto/stylemotion/v1.
add_library(stylemotion_proto stylemotion/v1/animation.proto)
protobuf_generate(TARGET stylemotion_proto LANGUAGE cpp
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET stylemotion_proto LANGUAGE grpc
                  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
                  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(stylemotion_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(stylemotion_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
