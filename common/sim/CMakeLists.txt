# common/sim: forests, stereo camera (ideal, rendered pairs + SGBM, calibrated noisy), vehicle, run monitor.
# OpenCV (StereoSGBM) is a private dependency: no OpenCV type appears in the public headers.
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d)
scrollgrid_module(sim
  SOURCES src/forest.cc src/camera.cc src/scenario.cc src/mission.cc src/texture.cc src/stereo_renderer.cc
          src/sgbm.cc src/disparity_source.cc src/disparity_calibration.cc src/vehicle.cc src/run_monitor.cc
          src/world_file.cc
          src/bvh.cc src/tree_mesh.cc src/mesh_scene.cc
          src/octomap_world.cc src/world.cc
          src/voxelise.cc
  DEPS scrollgrid::occupancy)
target_link_libraries(scrollgrid_sim PRIVATE ${OpenCV_LIBS})
target_include_directories(scrollgrid_sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
# The tree models are COLLADA files read with assimp (private); the project's copy is found at run time
# in the source tree, or where $SCROLLGRID_TREE_MODELS points.
find_package(assimp REQUIRED)
target_link_libraries(scrollgrid_sim PRIVATE assimp::assimp)
# Embree casts the camera's rays on the tree meshes (mesh_scene.cc); private as well.
find_package(embree 3 REQUIRED)
target_link_libraries(scrollgrid_sim PRIVATE embree)
target_compile_definitions(scrollgrid_sim
  PRIVATE SCROLLGRID_TREE_MODEL_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data/forest_gen/models_low_res")
# liboctomap (OctoMap .bt worlds, octomap_world.cc) is private as well: no octomap type in the headers.
find_package(octomap REQUIRED)
target_link_libraries(scrollgrid_sim PRIVATE ${OCTOMAP_LIBRARIES})
target_include_directories(scrollgrid_sim SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
# tinyxml2 reads and writes the Gazebo world files (src/world_file.cc); private as well.
find_package(tinyxml2 REQUIRED)
target_link_libraries(scrollgrid_sim PRIVATE tinyxml2::tinyxml2)
