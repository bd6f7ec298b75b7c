# server: the gRPC animation service (issue 3). stylemotion_server_lib holds everything
# but main(), so tests can run the server in-process.
add_library(stylemotion_server_lib
  admission.cc
  bake.cc
  conversions.cc
  crowd.cc
  frame_output.cc
  model_registry.cc
  monotonic_clock.cc
  frame_pacer.cc
  latency_histogram.cc
  connection_guard.cc
  http2_frames.cc
  memory_trimmer.cc
  metrics.cc
  metrics_http.cc
  outbox.cc
  raw_messages.cc
  requests.cc
  goal_requests.cc
  scheduler.cc
  scheduler_commands.cc
  server.cc
  service.cc
  session.cc
  tenant_quota.cc
  tenant_tokens.cc
  tls_credentials.cc
  types.cc
  worker_pool.cc
)
target_include_directories(stylemotion_server_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stylemotion_server_lib
  PUBLIC
    stylemotion_models
    stylemotion_proto
    stylemotion_pem
    gRPC::grpc++
    gRPC::grpc++_reflection
    absl::status
    absl::statusor
    absl::strings
    absl::str_format
    absl::synchronization
    absl::time
  PRIVATE
    absl::cleanup
    absl::random_random
    Threads::Threads
    PkgConfig::HTTPLIB
)

add_executable(stylemotion-server main.cc)
target_link_libraries(stylemotion-server PRIVATE stylemotion_server_lib absl::flags
                      absl::flags_parse absl::flags_usage)
