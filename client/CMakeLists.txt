# client: the C++ client library (stylemotion_client) and the `stylemotion` CLI.
# Depends only on stylemotion_proto and common/ (with its TLS file checks); the
# CLI's --record uses the library's own BVH writer (bvh_recorder.h), so nothing here
# links the model code.
add_library(stylemotion_client
  bvh_recorder.cc
  client.cc
  goal_schedule.cc
  gltf_writer.cc
  locomotion_goals.cc
  osc_packet.cc
  percentile.cc
  request_builders.cc
  resumable_session.cc
  style_schedule.cc
  style_sender.cc
  tls_credentials.cc
  types.cc
  update_log.cc
  vmc_encoder.cc
  vmc_sender.cc
  waypoint_course.cc
)
target_include_directories(stylemotion_client PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stylemotion_client PRIVATE nlohmann_json::nlohmann_json)
target_link_libraries(stylemotion_client
  PUBLIC stylemotion_proto stylemotion_common stylemotion_pem gRPC::grpc++ absl::status absl::statusor
         absl::strings absl::str_format absl::synchronization absl::time
)

# The client tools' TLS flags, defined once.
add_library(stylemotion_client_tls_flags tls_flags.cc)
target_link_libraries(stylemotion_client_tls_flags PUBLIC stylemotion_client absl::flags)

add_executable(stylemotion cli_main.cc cli_checks.cc stream_status.cc)
target_link_libraries(stylemotion PRIVATE stylemotion_client stylemotion_client_tls_flags absl::flags absl::flags_config
                      absl::flags_parse absl::flags_reflection absl::flags_usage
                      absl::strings)

# stylemotion-loadtest (issue 5, section 2): the engine is a library so the tests
# can drive it; the binary only parses flags (style guide section 7).
add_library(stylemotion_loadtest_lib
  capacity_search.cc
  load_driver.cc
  load_options.cc
  load_report.cc
  load_session_run.cc
  process_stats.cc
)
target_include_directories(stylemotion_loadtest_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stylemotion_loadtest_lib
  PUBLIC stylemotion_client absl::status absl::statusor absl::strings
         absl::str_format absl::synchronization absl::time
  PRIVATE nlohmann_json::nlohmann_json
)
add_executable(stylemotion-loadtest loadtest_main.cc)
target_link_libraries(stylemotion-loadtest PRIVATE stylemotion_loadtest_lib
                      stylemotion_client_tls_flags absl::flags
                      absl::flags_parse absl::flags_usage absl::strings
                      stylemotion_render)  # --plot_png
