# Client tests. Unit tests need only the client library (and models/mocap to parse the
# BVH files back); the integration tests start the real stylemotion-server binary on a
# loopback port with the models from STYLEMOTION_MODELS_DIR, else
# ${STYLEMOTION_SOURCE_DIR}/models/trained.
stylemotion_test(client_client_test SOURCES client_test.cc LIBS stylemotion_client)
stylemotion_test(client_osc_vmc_test SOURCES osc_vmc_test.cc LIBS stylemotion_client)
stylemotion_test(client_goal_schedule_test SOURCES goal_schedule_test.cc LIBS stylemotion_client)
stylemotion_test(client_style_schedule_test SOURCES style_schedule_test.cc
                 LIBS stylemotion_client)
stylemotion_test(client_style_sender_test SOURCES style_sender_test.cc
                 LIBS stylemotion_client)
stylemotion_test(client_update_log_test SOURCES update_log_test.cc
                 LIBS stylemotion_client)
stylemotion_test(client_bvh_recorder_test SOURCES bvh_recorder_test.cc
                 LIBS stylemotion_client stylemotion_mocap)

# Integration tests against the real server binary (server/ is configured first).
stylemotion_test(client_session_test SOURCES session_test.cc
                 LIBS stylemotion_client stylemotion_mocap)
stylemotion_test(client_cli_test SOURCES cli_test.cc
                 LIBS stylemotion_client stylemotion_mocap)
stylemotion_test(client_steering_session_test SOURCES steering_session_test.cc
                 LIBS stylemotion_client stylemotion_mocap)
stylemotion_test(client_humanoid_rig_session_test SOURCES humanoid_rig_session_test.cc
                 LIBS stylemotion_client stylemotion_mocap)
stylemotion_test(client_crowd_session_test SOURCES crowd_session_test.cc
                 LIBS stylemotion_client stylemotion_mocap)
# Resume on another server: three servers, a drain and a kill -9 (issue 26).
stylemotion_test(client_resumable_session_test SOURCES resumable_session_test.cc
                 LIBS stylemotion_client stylemotion_mocap)
foreach(t client_session_test client_cli_test client_steering_session_test
          client_humanoid_rig_session_test client_crowd_session_test
          client_resumable_session_test)
  target_compile_definitions(${t} PRIVATE
    STYLEMOTION_SERVER_PATH="$<TARGET_FILE:stylemotion-server>"
    STYLEMOTION_CLI_PATH="$<TARGET_FILE:stylemotion>")
  add_dependencies(${t} stylemotion-server stylemotion)
  set_tests_properties(${t} PROPERTIES TIMEOUT 600 LABELS "client;integration")
endforeach()

# Bearer tokens through the library, the CLI and the load tester.
stylemotion_test(client_bearer_token_test SOURCES bearer_token_test.cc
                 LIBS stylemotion_client)
target_compile_definitions(client_bearer_token_test PRIVATE
  STYLEMOTION_SERVER_PATH="$<TARGET_FILE:stylemotion-server>"
  STYLEMOTION_CLI_PATH="$<TARGET_FILE:stylemotion>"
  STYLEMOTION_LOADTEST_PATH="$<TARGET_FILE:stylemotion-loadtest>")
add_dependencies(client_bearer_token_test stylemotion-server stylemotion stylemotion-loadtest)
set_tests_properties(client_bearer_token_test PROPERTIES TIMEOUT 120 LABELS "client;integration")

# The load tester: unit tests (loopback rule, percentiles, JSON) and short runs
# against the real server binary.
stylemotion_test(client_load_driver_test SOURCES load_driver_test.cc
                 LIBS stylemotion_loadtest_lib nlohmann_json::nlohmann_json)
target_compile_definitions(client_load_driver_test PRIVATE
  STYLEMOTION_SERVER_PATH="$<TARGET_FILE:stylemotion-server>"
  STYLEMOTION_LOADTEST_PATH="$<TARGET_FILE:stylemotion-loadtest>")
add_dependencies(client_load_driver_test stylemotion-server stylemotion-loadtest)
set_tests_properties(client_load_driver_test PROPERTIES TIMEOUT 180 LABELS "client;integration")

# The Python agent example (client/python/) against the real server binary, with stubs
# from protoc and Debian's grpc_python_plugin and Debian's python3-grpcio.
add_test(NAME client_python_agent_example
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python_agent_test.sh
                 $<TARGET_FILE:stylemotion-server> ${PROJECT_SOURCE_DIR}/models/trained
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/python_agent)
set_tests_properties(client_python_agent_example PROPERTIES TIMEOUT 120
                     LABELS "client;integration")

# `stylemotion vmc` received by an independent OSC decoder (npm `osc`): every
# humanoid bone per frame, unit quaternions, the frame rate, world positions
# rebuilt within 1 mm of the server's (issue 25, VMC).
add_test(NAME client_vmc_stream
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vmc_test.sh
                 $<TARGET_FILE:stylemotion-server> $<TARGET_FILE:stylemotion>
                 ${PROJECT_SOURCE_DIR}/models/trained ${CMAKE_CURRENT_BINARY_DIR}/vmc)
set_tests_properties(client_vmc_stream PROPERTIES TIMEOUT 120
                     LABELS "client;integration")

# `stylemotion bake --gltf`: the Khronos validator reports no errors and three.js's
# GLTFLoader plays the clip in headless Chromium (issue 25, glTF export).
add_test(NAME client_gltf_export
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/gltf_test.sh
                 $<TARGET_FILE:stylemotion-server> $<TARGET_FILE:stylemotion>
                 ${PROJECT_SOURCE_DIR}/models/trained ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/gltf)
set_tests_properties(client_gltf_export PROPERTIES TIMEOUT 120
                     LABELS "client;integration")
