find_package(GTest REQUIRED)
include(GoogleTest)

# the tests of the layers up to the runtime (core, body, io, retarget, synth, physics, render, nn,
# pipeline): in the suite, and alone for the sanitizer pass (psp_core_tests below)
set(PSP_CORE_TEST_SOURCES
  rotation_test.cpp
  half_test.cpp
  skeleton_test.cpp
  kinematics_test.cpp
  bvh_test.cpp
  asf_amc_test.cpp
  bad_input_test.cpp
  name_map_test.cpp
  retarget_test.cpp
  render_test.cpp
  body_model_test.cpp
  mass_test.cpp
  body_tables_test.cpp
  eskf_test.cpp
  synth_test.cpp
  augment_test.cpp
  qp_test.cpp
  imu_recording_test.cpp
  calibration_test.cpp
  interchange_test.cpp
  sensor_streams_test.cpp
  bids_motion_test.cpp
  standing_calibration_test.cpp
  joint_angles_test.cpp
  sequence_reader_test.cpp
)
# one binary for the whole suite (start-up costs add up once torch joins; deps_eval section 1)
add_executable(psp_tests
  test_main.cpp
  ${PSP_CORE_TEST_SOURCES}
  shared_data_test.cpp
  dataset_test.cpp
  view_test.cpp
  contact_timing_test.cpp
  physics_test.cpp
  pose_features_test.cpp
  live_test.cpp
  import_test.cpp
  start_pose_test.cpp
  standing_test.cpp
)
target_link_libraries(psp_tests PRIVATE psp GTest::gtest PkgConfig::CAIRO ${CMAKE_DL_LIBS})
target_compile_definitions(psp_tests PRIVATE PSP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           PSP_BINARY="$<TARGET_FILE:psp_cli>")
target_include_directories(psp_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
gtest_discover_tests(psp_tests DISCOVERY_TIMEOUT 60)

# The sanitizer pass of CI (scripts/sanitize.sh --ci; issue 16: keep CI well under 30 minutes):
# PSP_CORE_TEST_SOURCES, readers of untrusted input and the numerics first. Built only on request.
add_executable(psp_core_tests EXCLUDE_FROM_ALL test_main.cpp ${PSP_CORE_TEST_SOURCES})
target_link_libraries(psp_core_tests PRIVATE psp_retarget psp_synth psp_render psp_runtime GTest::gtest
                      PkgConfig::CAIRO ${CMAKE_DL_LIBS})
target_include_directories(psp_core_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(psp_core_tests PRIVATE PSP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           PSP_BINARY="$<TARGET_FILE:psp_cli>")

# ctest's PASS_REGULAR_EXPRESSION ignores the exit status: tests that look for a line in the
# output run through this instead, which also needs the status expected (ok: 0, fail: not 0)
set(PSP_EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/expect_output.sh)
# ... and none is added back: no uncommented PASS_REGULAR_EXPRESSION in this file
add_test(NAME tests.exit_status_checked
         COMMAND sh -c "! grep -n -v '^ *#' ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt | grep 'PASS_REGULAR_EXPRESSIO[N]'")
set_tests_properties(tests.exit_status_checked PROPERTIES LABELS "quick")

# the layer order of src/ (docs/architecture.md, Layers): every include checked
add_test(NAME layers.includes COMMAND ${PSP_EXPECT} ok "every include follows the layer order"
                 ${PSP_LAYER_CHECK})
set_tests_properties(layers.includes PROPERTIES LABELS "quick")

# end-to-end: the CLI on the committed sample
set(SAMPLE ${PROJECT_SOURCE_DIR}/samples/hop_wave.bvh)
add_test(NAME cli.convert_sample
         COMMAND psp_cli convert ${SAMPLE} ${CMAKE_CURRENT_BINARY_DIR}/sample_out.bvh
                 --report ${CMAKE_CURRENT_BINARY_DIR}/sample_report.json)
add_test(NAME cli.render_sample
         COMMAND psp_cli render ${SAMPLE} ${CMAKE_CURRENT_BINARY_DIR}/sample.png --frames 4)
add_test(NAME cli.rejects_garbage
         COMMAND psp_cli convert ${PROJECT_SOURCE_DIR}/tests/fixtures/garbage.bvh ${CMAKE_CURRENT_BINARY_DIR}/x.bvh)
set_tests_properties(cli.rejects_garbage PROPERTIES WILL_FAIL TRUE)
set_tests_properties(cli.convert_sample cli.render_sample cli.rejects_garbage PROPERTIES LABELS "cli;quick")

# psp synth end to end on the sample (no shared data needed)
add_test(NAME cli.synth_sample
         COMMAND psp_cli synth --motions ${SAMPLE} --bodies 2 --noise realistic --out ${CMAKE_CURRENT_BINARY_DIR}/synth_out)
set_tests_properties(cli.synth_sample PROPERTIES LABELS "cli;quick")

# the README's main job: the shipped networks on the committed child recording
add_test(NAME cli.demo COMMAND ${PSP_EXPECT} ok "\\| psp \\| [0-9.]+ \\|"
                 $<TARGET_FILE:psp_cli> demo --out ${CMAKE_CURRENT_BINARY_DIR}/demo_out)
set_tests_properties(cli.demo PROPERTIES LABELS "cli")
# a body file from psp body --json drives the tracker
add_test(NAME cli.body_json COMMAND psp_cli body --age 6 --sex f --height 115 --json ${CMAKE_CURRENT_BINARY_DIR}/body6.json)
add_test(NAME cli.track_body_file
         COMMAND ${PSP_EXPECT} ok "SIP error [0-9.]+ deg"
                 $<TARGET_FILE:psp_cli> track ${PROJECT_SOURCE_DIR}/samples/demo_child.npz --body ${CMAKE_CURRENT_BINARY_DIR}/body6.json
                 --out ${CMAKE_CURRENT_BINARY_DIR}/track_body6.npz)
set_tests_properties(cli.body_json PROPERTIES FIXTURES_SETUP body6 LABELS "cli")
set_tests_properties(cli.track_body_file PROPERTIES FIXTURES_REQUIRED body6 LABELS "cli")
# raw sensors: simulated mountings, psp calibrate, then tracking through the calibration
set(RAW ${CMAKE_CURRENT_BINARY_DIR}/raw_demo.npz)
add_test(NAME cli.make_raw COMMAND psp_cli make-raw ${PROJECT_SOURCE_DIR}/samples/demo_child.npz ${RAW} --seed 3)
add_test(NAME cli.calibrate COMMAND ${PSP_EXPECT} ok "stillness: 95th-percentile movement 0.[0-9]+ deg"
                 $<TARGET_FILE:psp_cli> calibrate ${RAW} --align 0:1 --tpose 1:3 --out ${CMAKE_CURRENT_BINARY_DIR}/cal.json)
add_test(NAME cli.track_raw COMMAND ${PSP_EXPECT} ok "SIP error [0-9.]+ deg"
                 $<TARGET_FILE:psp_cli> track ${RAW} --calibration ${CMAKE_CURRENT_BINARY_DIR}/cal.json
                 --out ${CMAKE_CURRENT_BINARY_DIR}/raw_track.bvh)
add_test(NAME cli.track_raw_needs_calibration COMMAND ${PSP_EXPECT} fail "run psp calibrate"
                 $<TARGET_FILE:psp_cli> track ${RAW} --out ${CMAKE_CURRENT_BINARY_DIR}/x2.bvh)
set_tests_properties(cli.make_raw PROPERTIES FIXTURES_SETUP raw LABELS "cli")
set_tests_properties(cli.calibrate PROPERTIES FIXTURES_REQUIRED raw FIXTURES_SETUP cal LABELS "cli")
set_tests_properties(cli.track_raw PROPERTIES FIXTURES_REQUIRED "raw;cal" LABELS "cli")
set_tests_properties(cli.track_raw_needs_calibration PROPERTIES FIXTURES_REQUIRED raw LABELS "cli")
# a malformed recording is refused with its file and field named
add_test(NAME cli.track_rejects_bad_recording
         COMMAND ${PSP_EXPECT} fail "unknown recording type"
                 $<TARGET_FILE:psp_cli> track ${PROJECT_SOURCE_DIR}/tests/fixtures/garbage.bvh --height 110 --out ${CMAKE_CURRENT_BINARY_DIR}/x.bvh)
set_tests_properties(cli.track_rejects_bad_recording PROPERTIES LABELS "cli")

# networks: a separate binary, so that the main suite does not pay torch's start-up
add_executable(psp_nn_tests test_main.cpp nn_test.cpp sequence_stream_test.cpp
               shape_estimate_test.cpp)
target_link_libraries(psp_nn_tests PRIVATE psp psp_nn GTest::gtest ${PSP_OPENBLAS_RPATH})
target_include_directories(psp_nn_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(psp_nn_tests PRIVATE PSP_NN_TESTS="$<TARGET_FILE:psp_nn_tests>")
gtest_discover_tests(psp_nn_tests DISCOVERY_TIMEOUT 120)

# psp train on the synthesized sample (a tiny network, two epochs): the command runs end to end
set_tests_properties(cli.synth_sample PROPERTIES FIXTURES_SETUP synth_sample)
add_test(NAME cli.train_ra_sample
         COMMAND psp_cli train --net ra --data ${CMAKE_CURRENT_BINARY_DIR}/synth_out
                 --val ${CMAKE_CURRENT_BINARY_DIR}/synth_out/train --out ${CMAKE_CURRENT_BINARY_DIR}/train_out
                 --hidden 8 --layers 1 --epochs 2 --batch 2 --window 60)
set_tests_properties(cli.train_ra_sample PROPERTIES FIXTURES_REQUIRED synth_sample LABELS "cli")
# fine-tuning the shipped estimator: psp train --init models --only vel starts pnp_vel from the
# shipped (float16) weights and copies the other sub-networks, so the estimator is whole
add_test(NAME cli.train_fine_tunes_the_shipped_estimator
         COMMAND ${PSP_EXPECT} ok "pnp_fict taken from .*pnp_vel starts from .*models/pnp_vel.npz.*pnp validation: "
                 $<TARGET_FILE:psp_cli> train --net pnp --init ${PROJECT_SOURCE_DIR}/models --only vel
                 --data ${CMAKE_CURRENT_BINARY_DIR}/synth_out --val ${CMAKE_CURRENT_BINARY_DIR}/synth_out/train
                 --out ${CMAKE_CURRENT_BINARY_DIR}/fine_tune_out --hidden 256 --layers 3 --epochs 1
                 --batch 2 --window 60 --lr 1e-5)
set_tests_properties(cli.train_fine_tunes_the_shipped_estimator PROPERTIES FIXTURES_REQUIRED synth_sample LABELS "cli")
# issue 18 end to end on the sample: a tiny kinematic network, series of one body (psp synth
# --series), the stature calibration fitted on them, psp shape with it on the demo recording (the
# numbers mean nothing here)
# --froude: a 110 cm body replays the motion at its natural tempo, sqrt(176.8 / 110) = 1.268x
add_test(NAME cli.synth_froude_tempo
         COMMAND ${PSP_EXPECT} ok "\"augment\": *\"speed 1\\.268\""
                 sh -c "$<TARGET_FILE:psp_cli> synth --motions ${SAMPLE} --bodies 1 --mode paper --height-range 110 110 --froude --out ${CMAKE_CURRENT_BINARY_DIR}/synth_froude_out > /dev/null && cat ${CMAKE_CURRENT_BINARY_DIR}/synth_froude_out/manifest.json")
set_tests_properties(cli.synth_froude_tempo PROPERTIES LABELS "cli;quick")
# --clips: only the files whose name matches (the manifest says so); none matching is an error
add_test(NAME cli.synth_clips_selects
         COMMAND ${PSP_EXPECT} ok "synthesised 1 sequences from 1 clips.*\"clips\": *\\[[^]]*\"hop_\\*\""
                 sh -c "$<TARGET_FILE:psp_cli> synth --motions ${SAMPLE} --bodies 1 --clips 'nothing*' 'hop_*' --out ${CMAKE_CURRENT_BINARY_DIR}/synth_clips_out && cat ${CMAKE_CURRENT_BINARY_DIR}/synth_clips_out/manifest.json")
add_test(NAME cli.synth_clips_none_match
         COMMAND ${PSP_EXPECT} fail "no motion files to synthesise \\(check --motions, --split, --clips"
                 $<TARGET_FILE:psp_cli> synth --motions ${SAMPLE} --bodies 1 --clips "walk_*" --out ${CMAKE_CURRENT_BINARY_DIR}/synth_clips_none)
# --exclude: a matching file is left out (none left is the same error), and the manifest says so
add_test(NAME cli.synth_exclude_keeps_the_rest
         COMMAND ${PSP_EXPECT} ok "synthesised 1 sequences from 1 clips.*\"exclude\": *\\[[^]]*\"walk_\\*\""
                 sh -c "$<TARGET_FILE:psp_cli> synth --motions ${SAMPLE} --bodies 1 --exclude 'walk_*' --out ${CMAKE_CURRENT_BINARY_DIR}/synth_exclude_out && cat ${CMAKE_CURRENT_BINARY_DIR}/synth_exclude_out/manifest.json")
add_test(NAME cli.synth_exclude_all
         COMMAND ${PSP_EXPECT} fail "no motion files to synthesise \\(check --motions, --split, --clips, --exclude"
                 $<TARGET_FILE:psp_cli> synth --motions ${SAMPLE} --bodies 1 --clips "hop_*" --exclude "hop_w*" --out ${CMAKE_CURRENT_BINARY_DIR}/synth_exclude_none)
set_tests_properties(cli.synth_clips_selects cli.synth_clips_none_match cli.synth_exclude_keeps_the_rest
                     cli.synth_exclude_all PROPERTIES LABELS "cli;quick")
add_test(NAME cli.synth_series_sample
         COMMAND ${PSP_EXPECT} ok "synthesised 12 sequences"
                 $<TARGET_FILE:psp_cli> synth --motions ${SAMPLE} --split train --series 6 --bodies 12 --noise realistic
                 --out ${CMAKE_CURRENT_BINARY_DIR}/series12_out)
set_tests_properties(cli.synth_series_sample PROPERTIES FIXTURES_SETUP series_sample LABELS "cli")
add_test(NAME cli.train_kin_sample
         COMMAND psp_cli train --net kin --data ${CMAKE_CURRENT_BINARY_DIR}/synth_out
                 --val ${CMAKE_CURRENT_BINARY_DIR}/synth_out/train --out ${CMAKE_CURRENT_BINARY_DIR}/shape_out
                 --hidden 8 --layers 1 --epochs 2 --batch 1 --window 60)
set_tests_properties(cli.train_kin_sample PROPERTIES FIXTURES_REQUIRED synth_sample
                     FIXTURES_SETUP kin_net LABELS "cli")
add_test(NAME cli.shape_fit_sample
         COMMAND ${PSP_EXPECT} ok "fit after .* s of motion: ln h = .*wrote .*shape_calibration.json"
                 $<TARGET_FILE:psp_cli> shape-fit --data ${CMAKE_CURRENT_BINARY_DIR}/series12_out
                 --models ${CMAKE_CURRENT_BINARY_DIR}/shape_out --seconds 4 6 --segment 2 --segment-power 16)
set_tests_properties(cli.shape_fit_sample PROPERTIES FIXTURES_REQUIRED "series_sample;kin_net"
                     FIXTURES_SETUP shape_net LABELS "cli")
# the energy sums once a second, for studies of other weightings (docs/shape.md)
add_test(NAME cli.shape_fit_dump_blocks
         COMMAND ${PSP_EXPECT} ok "wrote .*blocks.csv \\([1-9][0-9]* rows"
                 $<TARGET_FILE:psp_cli> shape-fit --data ${CMAKE_CURRENT_BINARY_DIR}/series12_out
                 --models ${CMAKE_CURRENT_BINARY_DIR}/shape_out --dump-blocks ${CMAKE_CURRENT_BINARY_DIR}/shape_out/blocks.csv)
set_tests_properties(cli.shape_fit_dump_blocks PROPERTIES FIXTURES_REQUIRED "series_sample;kin_net"
                     LABELS "cli")
add_test(NAME cli.shape_demo
         COMMAND ${PSP_EXPECT} ok "stature [0-9.]+ cm \\+- [0-9.]+ cm .*wrote .*demo_body.json"
                 $<TARGET_FILE:psp_cli> shape ${PROJECT_SOURCE_DIR}/samples/demo_child.npz --models ${CMAKE_CURRENT_BINARY_DIR}/shape_out
                 --json ${CMAKE_CURRENT_BINARY_DIR}/shape_out/demo_body.json)
set_tests_properties(cli.shape_demo PROPERTIES FIXTURES_REQUIRED shape_net LABELS "cli")
# the same with a memory limit below the data: psp train streams it from the files
add_test(NAME cli.train_streams_above_its_memory_limit
         COMMAND ${PSP_EXPECT} ok "data streamed: [0-9]+ files, [0-9]+ reads, at most 0 MB resident"
                 $<TARGET_FILE:psp_cli> train --net rv --data ${CMAKE_CURRENT_BINARY_DIR}/synth_out
                 --val ${CMAKE_CURRENT_BINARY_DIR}/synth_out/train --out ${CMAKE_CURRENT_BINARY_DIR}/train_stream_out
                 --hidden 8 --layers 1 --epochs 2 --batch 1 --window 60 --memory-mb 0.05)
set_tests_properties(cli.train_streams_above_its_memory_limit PROPERTIES FIXTURES_REQUIRED synth_sample
                     LABELS "cli")
# live capture over loopback UDP: lossy, reordered, one sensor missing for 1 s (docs/live.md)
add_test(NAME cli.live_loopback
         COMMAND ${PSP_EXPECT} ok "frames compared"
                 ${CMAKE_CURRENT_SOURCE_DIR}/live_loopback.sh $<TARGET_FILE:psp_cli> ${PROJECT_SOURCE_DIR}/samples/demo_child.npz
                 ${CMAKE_CURRENT_BINARY_DIR}/live_loopback)
set_tests_properties(cli.live_loopback PROPERTIES LABELS "cli")
# issue 18: psp live --height auto converges on the streamed demo and switches without a jump
add_test(NAME cli.live_auto_height
         COMMAND ${PSP_EXPECT} ok "switched without a jump"
                 ${CMAKE_CURRENT_SOURCE_DIR}/live_auto_height.sh $<TARGET_FILE:psp_cli> ${PROJECT_SOURCE_DIR}/samples/demo_child.npz
                 ${CMAKE_CURRENT_BINARY_DIR}/live_auto_height)
set_tests_properties(cli.live_auto_height PROPERTIES LABELS "cli")
# live: bad options are refused with the option and field named
add_test(NAME cli.live_rejects_bad_source COMMAND ${PSP_EXPECT} fail "expected udp:PORT, slimevr"
                 $<TARGET_FILE:psp_cli> live --source tcp:9750 --height 110)
add_test(NAME cli.live_rejects_bad_vmc
         COMMAND ${PSP_EXPECT} fail "--vmc 127.0.0.1:99999: port: expected 1-65535"
                 $<TARGET_FILE:psp_cli> live --source replay:${PROJECT_SOURCE_DIR}/samples/demo_child.npz --height 110 --vmc 127.0.0.1:99999)
add_test(NAME cli.send_rejects_bad_drop
         COMMAND ${PSP_EXPECT} fail "SENSOR: expected a site name"
                 $<TARGET_FILE:psp_cli> send ${PROJECT_SOURCE_DIR}/samples/demo_child.npz --to udp:127.0.0.1:9 --drop elbow:1:2)
set_tests_properties(cli.live_rejects_bad_source PROPERTIES LABELS "cli")
set_tests_properties(cli.live_rejects_bad_vmc PROPERTIES LABELS "cli")
set_tests_properties(cli.send_rejects_bad_drop PROPERTIES LABELS "cli")
# the browser viewer in headless Chromium (issue 9); skipped (77) without chromium / node / npm
add_test(NAME viewer.browser
         COMMAND ${PSP_EXPECT} ok "viewer test: ok.*live frames received: [0-9]+.*viewer test: ok"
                 ${CMAKE_CURRENT_SOURCE_DIR}/viewer_browser.sh $<TARGET_FILE:psp_cli> ${CMAKE_BINARY_DIR}/viewer-npm
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/viewer_browser)
set_tests_properties(viewer.browser PROPERTIES LABELS "viewer" SKIP_RETURN_CODE 77 TIMEOUT 400
                     FAIL_REGULAR_EXPRESSION "FAIL:")
# glTF export of the procedural sample (bone boxes without the data folder, the MPFB2 mesh with it)
add_test(NAME cli.export_glb
         COMMAND ${PSP_EXPECT} ok "wrote .*hop_wave.glb: [0-9]+ frames"
                 $<TARGET_FILE:psp_cli> export ${SAMPLE} --gltf ${CMAKE_CURRENT_BINARY_DIR}/hop_wave.glb --height 120 --no-mesh)
set_tests_properties(cli.export_glb PROPERTIES LABELS "cli")

# a newcomer without ../shared: psp body --json on the embedded shape space writes only finite
# numbers (com_m / inertia_kgm2 were uninitialised there: 3e-323 and NaN written as null)
add_test(NAME cli.body_json_without_data
         COMMAND ${CMAKE_COMMAND} -E env PSP_DATA_DIR=none
                 $<TARGET_FILE:psp_cli> body --age 6 --sex f --height 115 --json ${CMAKE_CURRENT_BINARY_DIR}/body6_nodata.json)
add_test(NAME cli.body_json_without_data_is_finite
         COMMAND /usr/bin/python3 -c "import json,math,sys; d=json.load(open(sys.argv[1])); bad=[]; w=lambda p,v: [w(p+'/'+str(k),x) for k,x in (v.items() if isinstance(v,dict) else enumerate(v))] if isinstance(v,(dict,list)) else (bad.append(p) if v is None or (isinstance(v,float) and not math.isfinite(v)) else None); w('',d); assert d['source'].startswith('embedded'), d['source']; sys.exit('not finite: '+' '.join(bad[:5]) if bad else 0)"
                 ${CMAKE_CURRENT_BINARY_DIR}/body6_nodata.json)
set_tests_properties(cli.body_json_without_data PROPERTIES FIXTURES_SETUP body6_nodata LABELS "cli;quick")
set_tests_properties(cli.body_json_without_data_is_finite PROPERTIES FIXTURES_REQUIRED body6_nodata LABELS "cli;quick")

# outputs never replace inputs, and a bad output is refused before the work (issue 16)
set(OWN ${CMAKE_CURRENT_BINARY_DIR}/own_input.npz)
add_test(NAME cli.own_input_copy COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/samples/demo_child.npz ${OWN})
add_test(NAME cli.track_refuses_to_overwrite_its_input COMMAND ${PSP_EXPECT} fail "refusing to overwrite it"
                 $<TARGET_FILE:psp_cli> track ${OWN} --out ${OWN})
add_test(NAME cli.track_input_survived COMMAND ${PSP_EXPECT} ok "SIP error [0-9.]+ deg"
                 $<TARGET_FILE:psp_cli> track ${OWN} --method pip --no-physics --out ${CMAKE_CURRENT_BINARY_DIR}/own_out.npz)
add_test(NAME cli.convert_refuses_to_overwrite_its_input COMMAND ${PSP_EXPECT} fail "refusing to overwrite it"
                 $<TARGET_FILE:psp_cli> convert ${SAMPLE} ${SAMPLE})
add_test(NAME cli.track_refuses_bad_out_before_tracking COMMAND ${PSP_EXPECT} fail "--out .*x.txt: .bvh or .npz expected"
                 $<TARGET_FILE:psp_cli> track ${OWN} --out ${CMAKE_CURRENT_BINARY_DIR}/x.txt)
set_tests_properties(cli.own_input_copy PROPERTIES FIXTURES_SETUP own LABELS "cli;quick")
set_tests_properties(cli.track_refuses_to_overwrite_its_input cli.convert_refuses_to_overwrite_its_input PROPERTIES
                     FIXTURES_REQUIRED own LABELS "cli;quick")
set_tests_properties(cli.track_input_survived PROPERTIES FIXTURES_REQUIRED own LABELS "cli" DEPENDS cli.track_refuses_to_overwrite_its_input)
set_tests_properties(cli.track_refuses_bad_out_before_tracking PROPERTIES FIXTURES_REQUIRED own LABELS "cli;quick")

# exit codes (README): 0 done, 1 the work failed, 2 usage; an unknown command is named
add_test(NAME cli.unknown_command COMMAND ${PSP_EXPECT} fail "unknown command 'bogus'"
                 $<TARGET_FILE:psp_cli> bogus)
set_tests_properties(cli.unknown_command PROPERTIES LABELS "cli;quick")
add_test(NAME cli.exit_codes COMMAND sh -c "$<TARGET_FILE:psp_cli> bogus 2>/dev/null; a=$?; $<TARGET_FILE:psp_cli> track 2>/dev/null; b=$?; $<TARGET_FILE:psp_cli> track /nonexistent.npz --height 110 --out /tmp/psp_x.npz 2>/dev/null; c=$?; $<TARGET_FILE:psp_cli> --help >/dev/null; d=$?; test $a$b$c$d = 2210")
set_tests_properties(cli.exit_codes PROPERTIES LABELS "cli;quick")

# BVH in metres for Blender (issue 16: track / live wrote cm only)
add_test(NAME cli.track_bvh_in_metres COMMAND psp_cli track ${PROJECT_SOURCE_DIR}/samples/demo_child.npz --method pip --no-physics
         --out ${CMAKE_CURRENT_BINARY_DIR}/track_m.bvh --out-unit m)
add_test(NAME cli.track_bvh_in_metres_reads_back COMMAND ${PSP_EXPECT} ok "body +[^,]+, 1\\.1[0-9]+ m"
                 $<TARGET_FILE:psp_cli> convert ${CMAKE_CURRENT_BINARY_DIR}/track_m.bvh
         ${CMAKE_CURRENT_BINARY_DIR}/track_m_back.bvh --unit m)
set_tests_properties(cli.track_bvh_in_metres PROPERTIES FIXTURES_SETUP track_m LABELS "cli")
set_tests_properties(cli.track_bvh_in_metres_reads_back PROPERTIES FIXTURES_REQUIRED track_m LABELS "cli")

# psp synth never writes into a folder holding another run (issue 16: a killed re-run mixed shards)
add_test(NAME cli.synth_refuses_another_runs_folder
         COMMAND ${PSP_EXPECT} fail "holds a synthesis with other arguments"
                 $<TARGET_FILE:psp_cli> synth --motions ${SAMPLE} --bodies 1 --seed 99 --out ${CMAKE_CURRENT_BINARY_DIR}/synth_out)
set_tests_properties(cli.synth_refuses_another_runs_folder PROPERTIES FIXTURES_REQUIRED synth_sample LABELS "cli")
