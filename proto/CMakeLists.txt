# proto/: the pipeline's messages (Protocol Buffers from Debian's protobuf-compiler / libprotobuf-dev).
# Generated C++ goes into the build tree; include as "scrollgrid/messages.pb.h".
find_package(Protobuf REQUIRED)
add_library(scrollgrid_proto STATIC ${CMAKE_CURRENT_SOURCE_DIR}/scrollgrid/messages.proto)
protobuf_generate(TARGET scrollgrid_proto LANGUAGE cpp IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(scrollgrid_proto SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(scrollgrid_proto PUBLIC protobuf::libprotobuf)
add_library(scrollgrid::proto ALIAS scrollgrid_proto)
