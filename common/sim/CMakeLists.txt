# common/sim: forests, stereo camera (ideal, rendered pairs + SGBM, calibrated noisy), vehicle, run monitor.
# OpenCV (StereoSGBM) is a private dependency: no OpenCV type appears in the public headers.
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d)
scrollgrid_module(sim
  SOURCES src/forest.cc src/camera.cc src/scenario.cc src/mission.cc src/texture.cc src/stereo_renderer.cc
          src/sgbm.cc src/disparity_source.cc src/disparity_calibration.cc src/vehicle.cc src/run_monitor.cc
  DEPS scrollgrid::occupancy)
target_link_libraries(scrollgrid_sim PRIVATE ${OpenCV_LIBS})
target_include_directories(scrollgrid_sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
