cmake_minimum_required(VERSION 3.16)
project(psp VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# every target alike (Eigen's alignment is part of the ABI between translation units): the networks'
# Eigen inference runs ~2x faster with AVX2 / FMA. Off for binaries meant for other machines.
option(PSP_NATIVE "optimise for the building machine's CPU (-march=native)" ON)
if(PSP_NATIVE)
  add_compile_options(-march=native -Wno-maybe-uninitialized)  # GCC 12 false positives in AVX-512 + Eigen
endif()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# AddressSanitizer + UndefinedBehaviorSanitizer on everything (scripts/sanitize.sh, CI's second pass)
option(PSP_SANITIZE "build with -fsanitize=address,undefined" OFF)
if(PSP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  add_compile_definitions(PSP_SANITIZE=1)
endif()
# Eigen's GEMM blocking buffers stay on the stack up to this size (the physics QP's products are
# ~300 KB): the per-frame path allocates nothing (docs/architecture.md)
add_compile_definitions(EIGEN_STACK_ALLOCATION_LIMIT=1048576)

set(PSP_STANDALONE OFF)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  set(PSP_STANDALONE ON)
endif()
option(PSP_BUILD_TESTS "build the GoogleTest suite" ${PSP_STANDALONE})
option(PSP_BUILD_BENCHMARKS "build Google Benchmark programs" ${PSP_STANDALONE})

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)  # its CMake config is broken (deps_eval 4)

# the core library: everything but the command-line front end
add_library(psp
  src/core/rotation.cpp
  src/core/progress.cpp
  src/body/skeleton.cpp
  src/body/kinematics.cpp
  src/body/motion.cpp
  src/body/mpfb2.cpp
  src/body/body_model.cpp
  src/body/skinning.cpp
  src/body/growth.cpp
  src/body/mass_properties.cpp
  src/body/imu_sites.cpp
  src/body/body_tables.cpp
  src/body/generated/body_tables_data.cpp
  src/io/text_reader.cpp
  src/io/bvh.cpp
  src/io/asf_amc.cpp
  src/io/source_skeleton.cpp
  src/io/name_maps.cpp
  src/io/retarget.cpp
  src/io/motion_file.cpp
  src/io/data_dir.cpp
  src/io/obj.cpp
  src/io/imu_csv.cpp
  src/io/npz.cpp
  src/io/output_path.cpp
  src/synth/eskf.cpp
  src/synth/orientation_check.cpp
  src/synth/contact_translation.cpp
  src/synth/imu_sim.cpp
  src/synth/split.cpp
  src/synth/body_sampling.cpp
  src/synth/dataset.cpp
  src/synth/augment.cpp
  src/physics/qp.cpp
  src/physics/physics_model.cpp
  src/physics/optimizer.cpp
  src/physics/tracking.cpp
  src/viz/stick_render.cpp
  src/viz/mesh_render.cpp
  src/viz/plot.cpp
  src/viz/png.cpp
  src/nn/rnn_params.cpp
  src/nn/fast_net.cpp
  src/nn/pose_features.cpp
  src/nn/estimator.cpp
  src/eval/pose_metrics.cpp
  src/eval/estimator_eval.cpp
  src/eval/retarget_eval.cpp
  src/pipeline/tracker.cpp
  src/eval/translation_metrics.cpp
  src/eval/track_eval.cpp
  src/eval/contact_timing.cpp
  src/io/imu_recording.cpp
  src/io/gltf.cpp
  src/io/smpl_npz.cpp
  src/pipeline/offline.cpp
  src/pipeline/calibration.cpp
  src/eval/figures.cpp
  src/eval/motion_diff.cpp
  src/live/native_protocol.cpp
  src/live/udp.cpp
  src/live/sensor_source.cpp
  src/live/slimevr.cpp
  src/live/frame_assembler.cpp
  src/live/live_calibration.cpp
  src/live/osc.cpp
  src/live/vmc.cpp
  src/live/websocket.cpp
  src/live/live_loop.cpp
  src/live/sender.cpp
  src/live/sensor_assign.cpp
  src/view/http_server.cpp
  src/view/view_results.cpp
)
add_library(psp::psp ALIAS psp)
target_include_directories(psp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(psp PRIVATE PSP_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(psp PUBLIC Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json
                      PRIVATE PkgConfig::CAIRO PkgConfig::LIBZIP ZLIB::ZLIB mujoco)  # plain -lmujoco: its CMake config is broken (deps_eval 2)
target_compile_options(psp PRIVATE -Wall -Wextra)

# the networks: the only target with LibTorch headers (deps_eval 1: ~15 s per TU)
find_package(Torch REQUIRED)
add_library(psp_nn src/nn/rnn.cpp)

target_link_libraries(psp_nn PUBLIC psp PRIVATE ${TORCH_LIBRARIES})
target_compile_options(psp_nn PRIVATE -Wall)
# OpenBLAS-OpenMP, not reference BLAS (20x slower training); DT_RPATH reaches libtorch's own lookup
set(PSP_OPENBLAS_RPATH "-Wl,--disable-new-dtags,-rpath,/usr/lib/x86_64-linux-gnu/openblas-openmp")

add_executable(psp_cli
  apps/psp/main.cpp
  apps/psp/cmd_convert.cpp
  apps/psp/cmd_render.cpp
  apps/psp/cmd_scan.cpp
  apps/psp/cmd_body.cpp
  apps/psp/cmd_body_report.cpp
  apps/psp/cmd_body_tables.cpp
  apps/psp/cmd_imu_check.cpp
  apps/psp/cmd_synth.cpp
  apps/psp/cmd_acc_plot.cpp
  apps/psp/cmd_physics_track.cpp
  apps/psp/cmd_train.cpp
  apps/psp/cmd_net_eval.cpp
  apps/psp/cmd_eval.cpp
  apps/psp/cmd_track.cpp
  apps/psp/cmd_make_recording.cpp
  apps/psp/cmd_demo.cpp
  apps/psp/cmd_calibrate.cpp
  apps/psp/cmd_live.cpp
  apps/psp/cmd_diff.cpp
  apps/psp/cmd_view.cpp
  apps/psp/motion_options.cpp
)
set_target_properties(psp_cli PROPERTIES OUTPUT_NAME psp RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
target_link_libraries(psp_cli PRIVATE psp psp_nn CLI11::CLI11 Threads::Threads ${PSP_OPENBLAS_RPATH})
target_include_directories(psp_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(psp_cli PRIVATE -Wall -Wextra)
target_compile_definitions(psp_cli PRIVATE PSP_VIEWER_DIR="${CMAKE_BINARY_DIR}/viewer")

# the browser viewer's static files (three.js and uPlot from npm, pinned by viewer/package-lock.json)
add_custom_target(viewer ALL
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scripts/build_viewer.sh ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_BINARY_DIR}
  COMMENT "viewer: static files into ${CMAKE_BINARY_DIR}/viewer"
  VERBATIM)

if(PSP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PSP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
