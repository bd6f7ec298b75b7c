# Server tests: unit tests of the model directory, the conversions (requests.h, conversions.h), the outbox and the threaded scheduler, the
# service end to end on loopback (in-process server, real channel), and the
# stylemotion-server binary.
# Models come from $STYLEMOTION_MODELS_DIR, else ${STYLEMOTION_SOURCE_DIR}/models/trained.

# Client stubs of the standard health and reflection services (subsets of the upstream
# protos; Debian ships no generated code for them).
add_library(server_test_protos protos/health.proto protos/reflection.proto)
protobuf_generate(TARGET server_test_protos LANGUAGE cpp
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET server_test_protos LANGUAGE grpc
                  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
                  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
                  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(server_test_protos PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(server_test_protos PUBLIC protobuf::libprotobuf gRPC::grpc++)

stylemotion_test(server_conversions_test SOURCES conversions_test.cc
                 LIBS stylemotion_server_lib)
stylemotion_test(server_outbox_test SOURCES outbox_test.cc LIBS stylemotion_server_lib)
stylemotion_test(server_session_log_test SOURCES session_log_test.cc
                 LIBS stylemotion_server_lib)
stylemotion_test(server_http2_frames_test SOURCES http2_frames_test.cc
                 LIBS stylemotion_server_lib)
stylemotion_test(server_admission_test SOURCES admission_test.cc
                 LIBS stylemotion_server_lib)
stylemotion_test(server_latency_histogram_test SOURCES latency_histogram_test.cc
                 LIBS stylemotion_server_lib)
stylemotion_test(server_frame_pacer_test SOURCES frame_pacer_test.cc
                 LIBS stylemotion_server_lib)
stylemotion_test(server_service_test SOURCES service_test.cc
                 LIBS stylemotion_server_lib server_test_protos)
stylemotion_test(server_metrics_test SOURCES metrics_test.cc
                 LIBS stylemotion_server_lib PkgConfig::HTTPLIB)
stylemotion_test(server_tenants_test SOURCES tenants_test.cc
                 LIBS stylemotion_server_lib server_test_protos)
stylemotion_test(server_main_test SOURCES main_test.cc
                 LIBS stylemotion_server_lib server_test_protos)
target_compile_definitions(server_main_test PRIVATE
                           STYLEMOTION_SERVER_BINARY="$<TARGET_FILE:stylemotion-server>")
add_dependencies(server_main_test stylemotion-server)
stylemotion_test(server_foot_contact_test SOURCES foot_contact_service_test.cc
                 LIBS stylemotion_server_lib)
stylemotion_test(server_model_registry_test SOURCES model_registry_test.cc
                 LIBS stylemotion_server_lib)
stylemotion_test(server_model_reload_test SOURCES model_reload_test.cc
                 LIBS stylemotion_server_lib PkgConfig::HTTPLIB)
stylemotion_test(server_tls_test SOURCES tls_test.cc
                 LIBS stylemotion_server_lib stylemotion_client PkgConfig::HTTPLIB)
stylemotion_test(server_options_test SOURCES server_options_test.cc
                 LIBS stylemotion_server_lib)
stylemotion_test(server_monotonic_clock_test SOURCES monotonic_clock_test.cc
                 LIBS stylemotion_server_lib)
# It loads every core for a second; alone, so no timing test runs beside it.
set_tests_properties(server_monotonic_clock_test PROPERTIES RUN_SERIAL TRUE)
stylemotion_test(server_scheduler_test SOURCES scheduler_test.cc
                 LIBS stylemotion_server_lib)

# The server is free of training code (house rule): none of models/'s training entry
# points is in its binary.
add_test(NAME server_links_no_training_code
         COMMAND sh -c "nm -C \"$<TARGET_FILE:stylemotion-server>\" | grep -E 'TrainFcrbm|TrainCrbm|LoadTrainingData' && exit 1 || exit 0")

# What the latency histograms cost per observation (docs/PERFORMANCE.md); ctest runs it
# once, briefly, so it cannot rot.
add_executable(latency_histogram_benchmark latency_histogram_benchmark.cc)
target_link_libraries(latency_histogram_benchmark PRIVATE stylemotion_server_lib
                      benchmark::benchmark)
add_test(NAME server_latency_histogram_benchmark_smoke
         COMMAND latency_histogram_benchmark --benchmark_min_time=0.01)
add_executable(monotonic_clock_benchmark monotonic_clock_benchmark.cc)
target_link_libraries(monotonic_clock_benchmark PRIVATE stylemotion_server_lib
                      benchmark::benchmark)
add_test(NAME server_monotonic_clock_benchmark_smoke
         COMMAND monotonic_clock_benchmark --benchmark_min_time=0.01)

# /metrics through the reference parser (python3-prometheus-client) after a CLI stream
# and a short load test.
add_test(NAME server_metrics_exposition
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/metrics_exposition_test.sh
                 $<TARGET_FILE:stylemotion-server> $<TARGET_FILE:stylemotion>
                 $<TARGET_FILE:stylemotion-loadtest> ${PROJECT_SOURCE_DIR}/models/trained
                 ${CMAKE_CURRENT_BINARY_DIR}/metrics_exposition)
set_tests_properties(server_metrics_exposition PROPERTIES TIMEOUT 120
                     LABELS "server;integration")

# Hostile clients (raw HTTP/2 from python3-h2) beside live sessions: bounded memory,
# on-time sessions, a scrape and a health check that answer, a small log.
add_test(NAME server_hostile_clients
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/hostile_clients_test.sh
                 $<TARGET_FILE:stylemotion-server> $<TARGET_FILE:stylemotion-loadtest>
                 ${PROJECT_SOURCE_DIR}/models/trained
                 ${CMAKE_CURRENT_BINARY_DIR}/hostile_clients)
set_tests_properties(server_hostile_clients PROPERTIES TIMEOUT 120
                     LABELS "server;integration")

# The binaries' TLS flags: mutual TLS between the server, the CLI and the load tester.
add_test(NAME server_tls_flags
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tls_cli_test.sh
                 $<TARGET_FILE:stylemotion-server> $<TARGET_FILE:stylemotion>
                 $<TARGET_FILE:stylemotion-loadtest> ${PROJECT_SOURCE_DIR}/models/trained
                 ${CMAKE_CURRENT_BINARY_DIR}/tls_flags)
set_tests_properties(server_tls_flags PROPERTIES TIMEOUT 120 LABELS "server;integration")

# Real-time pacing survives steps of the server's wall clock (libfaketime).
add_test(NAME server_clock_step
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/clock_step_test.sh
                 $<TARGET_FILE:stylemotion-server> $<TARGET_FILE:stylemotion>
                 ${PROJECT_SOURCE_DIR}/models/trained
                 ${CMAKE_CURRENT_BINARY_DIR}/clock_step)
set_tests_properties(server_clock_step PROPERTIES TIMEOUT 120
                     LABELS "server;integration")
