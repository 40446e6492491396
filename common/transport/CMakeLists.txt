# common/transport: Cyclone DDS (C API) carrying serialized messages on named topics, and a POSIX
# shared-memory ring for bulk data with descriptors over DDS. The algorithmic core does not depend on it.
find_package(CycloneDDS REQUIRED)
idlc_generate(TARGET scrollgrid_envelope_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/idl/envelope.idl WARNINGS no-implicit-extensibility)
scrollgrid_module(transport
  SOURCES src/dds.cc src/shm_ring.cc src/faults.cc
  DEPS scrollgrid::base)
target_link_libraries(scrollgrid_transport PRIVATE scrollgrid_envelope_idl CycloneDDS::ddsc rt)
