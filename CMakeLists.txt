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

# The library, one static target per layer (docs/architecture.md, "Layers"). A layer compiles
# against an include root that holds only its own folders and those of the layers below it
# (build/layers/<target>/, symlinks into src/), so an include that runs the wrong way does not
# compile. Tests, benchmarks and the CLI see all of src/ through the `psp` interface target.
set(PSP_LAYER_TABLE "")
function(psp_layer name)
  cmake_parse_arguments(L "" "" "OWN;SEES;SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${L_SOURCES})
  # for scripts/check_layers.cmake: "<target>:<own folders>:<visible folders>"
  if(L_OWN)
    string(REPLACE ";" " " own "${L_OWN}")
    string(REPLACE ";" " " sees "${L_SEES};${L_OWN}")
    set(PSP_LAYER_TABLE "${PSP_LAYER_TABLE}${name}: ${own}: ${sees}\n" PARENT_SCOPE)
  endif()
  set(root ${CMAKE_BINARY_DIR}/layers/${name})
  file(REMOVE_RECURSE ${root})
  file(MAKE_DIRECTORY ${root})
  foreach(folder ${L_SEES} ${L_OWN})
    file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/src/${folder} ${root}/${folder} SYMBOLIC)
  endforeach()
  target_include_directories(${name} PRIVATE ${root})
  target_compile_definitions(${name} PRIVATE PSP_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  target_link_libraries(${name} ${L_DEPS})
endfunction()

psp_layer(psp_core
  OWN core
  SOURCES
    src/core/rotation.cpp
    src/core/progress.cpp
    src/core/text_reader.cpp
  DEPS PUBLIC Eigen3::Eigen fmt::fmt)
psp_layer(psp_net
  OWN net
  SEES core
  SOURCES
    src/net/udp.cpp
  DEPS PUBLIC psp_core)
psp_layer(psp_body
  OWN body
  SEES core
  SOURCES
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
    src/body/user_body.cpp
    src/body/joint_angles.cpp
  DEPS PUBLIC psp_core nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB)
psp_layer(psp_io
  OWN io
  SEES core body
  SOURCES
    src/io/bvh.cpp
    src/io/asf_amc.cpp
    src/io/source_skeleton.cpp
    src/io/data_dir.cpp
    src/io/obj.cpp
    src/io/imu_csv.cpp
    src/io/npz.cpp
    src/io/output_path.cpp
    src/io/sensor_streams.cpp
    src/io/column_map.cpp
    src/io/bids_motion.cpp
    src/io/analysis_csv.cpp
    src/io/imu_recording.cpp
    src/io/gltf.cpp
    src/io/smpl_npz.cpp
  DEPS PUBLIC psp_body PRIVATE PkgConfig::LIBZIP ZLIB::ZLIB)
psp_layer(psp_render
  OWN render
  SEES core body
  SOURCES
    src/render/stick_render.cpp
    src/render/mesh_render.cpp
    src/render/plot.cpp
    src/render/png.cpp
  DEPS PUBLIC psp_body PRIVATE PkgConfig::CAIRO)
psp_layer(psp_retarget
  OWN retarget
  SEES core body io
  SOURCES
    src/retarget/name_maps.cpp
    src/retarget/retarget.cpp
    src/retarget/motion_file.cpp
  DEPS PUBLIC psp_io)
psp_layer(psp_synth
  OWN synth
  SEES core body io
  SOURCES
    src/synth/eskf.cpp
    src/synth/orientation_check.cpp
    src/synth/contact_translation.cpp
    src/synth/imu_sim.cpp
    src/synth/split.cpp
    src/synth/body_sampling.cpp
    src/synth/dataset.cpp
    src/synth/augment.cpp
    src/synth/synth_clip.cpp
  DEPS PUBLIC psp_io)
psp_layer(psp_physics
  OWN physics
  SEES core body
  SOURCES
    src/physics/qp.cpp
    src/physics/physics_model.cpp
    src/physics/optimizer.cpp
  DEPS PUBLIC psp_body PRIVATE mujoco)
psp_layer(psp_runtime
  OWN nn pipeline
  SEES core body io physics
  SOURCES
    src/nn/rnn_params.cpp
    src/nn/sequence_stream.cpp
    src/nn/fast_net.cpp
    src/nn/pose_features.cpp
    src/nn/estimator.cpp
    src/pipeline/tracker.cpp
    src/pipeline/mirror.cpp
    src/pipeline/offline.cpp
    src/pipeline/start_pose.cpp
    src/pipeline/shape_estimate.cpp
    src/pipeline/calibration.cpp
    src/pipeline/standing_calibration.cpp
  DEPS PUBLIC psp_io psp_physics)
psp_layer(psp_live
  OWN live
  SEES core net body io physics nn pipeline
  SOURCES
    src/live/native_protocol.cpp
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
  DEPS PUBLIC psp_net psp_runtime)
psp_layer(psp_train_data
  OWN train
  SEES core body io synth physics nn pipeline
  SOURCES
    src/train/sequences.cpp
  DEPS PUBLIC psp_synth psp_runtime)
psp_layer(psp_tools
  OWN eval view
  SEES core net body io render retarget synth physics nn pipeline train
  SOURCES
    src/eval/physics_track.cpp
    src/eval/pose_metrics.cpp
    src/eval/estimator_eval.cpp
    src/eval/retarget_eval.cpp
    src/eval/translation_metrics.cpp
    src/eval/track_eval.cpp
    src/eval/contact_timing.cpp
    src/eval/shape_eval.cpp
    src/eval/figures.cpp
    src/eval/motion_diff.cpp
    src/view/http_server.cpp
    src/view/view_results.cpp
  DEPS PUBLIC psp_net psp_render psp_retarget psp_train_data)
# plain -lmujoco above: its CMake config is broken (deps_eval 2); libzip by pkg-config (deps_eval 4)

# everything, for the CLI, the tests and the benchmarks
add_library(psp INTERFACE)
add_library(psp::psp ALIAS psp)
target_include_directories(psp INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(psp INTERFACE psp_tools psp_live)

# every include in src/ against the layer table, on every build (a header no layer source
# includes is checked too); the layers wait for it, so a wrong-way include fails the build first
file(WRITE ${CMAKE_BINARY_DIR}/layers/table.txt "${PSP_LAYER_TABLE}")
set(PSP_LAYER_CHECK ${CMAKE_COMMAND} -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/src -DTABLE=${CMAKE_BINARY_DIR}/layers/table.txt
    -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_layers.cmake)
add_custom_target(layer_check ALL COMMAND ${PSP_LAYER_CHECK} COMMENT "layers: every include in src/ against the layer table")
foreach(layer psp_core psp_net psp_body psp_io psp_render psp_retarget psp_synth psp_physics psp_runtime psp_live
        psp_train_data psp_tools)
  add_dependencies(${layer} layer_check)
endforeach()

# the networks: the only target with LibTorch headers (deps_eval 1: ~15 s per TU)
find_package(Torch REQUIRED)
# c10d's Gloo process group lives in libtorch_cpu; its headers include Gloo's (libgloo-dev)
find_library(PSP_GLOO gloo REQUIRED)
psp_layer(psp_nn SEES core body io nn SOURCES src/nn/rnn.cpp src/nn/distributed.cpp
          DEPS PUBLIC psp_runtime PRIVATE ${TORCH_LIBRARIES} ${PSP_GLOO})
# c10d's Reducer (reducer.hpp) includes a distributed-autograd header Debian's package lacks:
# declarations of it, only when missing (third_party_shims/.../context.h says why that is safe)
find_file(PSP_DIST_AUTOGRAD_CONTEXT torch/csrc/distributed/autograd/context/context.h
          PATHS ${TORCH_INCLUDE_DIRS} NO_DEFAULT_PATH)
if(NOT PSP_DIST_AUTOGRAD_CONTEXT)
  target_include_directories(psp_nn PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/third_party_shims)
endif()
set_target_properties(psp_nn PROPERTIES COMPILE_OPTIONS -Wall)  # -Wextra floods on torch's headers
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
  apps/psp/cmd_shape.cpp
  apps/psp/cmd_shape_eval.cpp
  apps/psp/cmd_shape_fit.cpp
  apps/psp/cmd_shrink_models.cpp
  apps/psp/height_option.cpp
  apps/psp/cmd_make_recording.cpp
  apps/psp/cmd_demo.cpp
  apps/psp/cmd_calibrate.cpp
  apps/psp/cmd_import.cpp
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
