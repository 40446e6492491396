# libFuzzer targets (SCROLLGRID_FUZZ=ON with clang; tools/fuzz.sh builds and runs them): the message
# decoders and the nodes behind them, shared-memory descriptors and segments, configuration text, Gazebo
# world files.
add_executable(fuzz_seeds fuzz_seeds.cc)
target_link_libraries(fuzz_seeds PRIVATE scrollgrid_service_nodes scrollgrid_options)
foreach(target messages bulk config)
  add_executable(fuzz_${target} fuzz_${target}.cc)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_messages PRIVATE scrollgrid_service_nodes scrollgrid_options)
target_link_libraries(fuzz_bulk PRIVATE scrollgrid::transport scrollgrid_options)
target_link_libraries(fuzz_config PRIVATE scrollgrid_service_runtime scrollgrid_options)
# Gazebo world files (common/sim world_file): parseWorld, and format -> parse of what it reads.
add_executable(fuzz_world_file world_file_fuzz.cc)
target_link_options(fuzz_world_file PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_world_file PRIVATE scrollgrid::sim scrollgrid_options)
# OctoMap .bt bytes (common/sim octomap_world): parseOctomap, then area share and voxelise of what it reads.
add_executable(fuzz_octomap octomap_fuzz.cc)
target_link_options(fuzz_octomap PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_octomap PRIVATE scrollgrid::sim scrollgrid_options)
