add_subdirectory(models)
add_subdirectory(client)
add_subdirectory(server)
add_subdirectory(proto)
add_subdirectory(fuzz)

# --help exits 0 and lists each binary's own flags.
add_test(NAME tools_help_exits_zero
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools_help_test.sh
                 server=$<TARGET_FILE:stylemotion-server>:models_dir
                 cli=$<TARGET_FILE:stylemotion>:server
                 loadtest=$<TARGET_FILE:stylemotion-loadtest>:sessions
                 server_tls=$<TARGET_FILE:stylemotion-server>:tls_client_ca_file
                 cli_tls=$<TARGET_FILE:stylemotion>:tls_ca_file
                 loadtest_tls=$<TARGET_FILE:stylemotion-loadtest>:tls_server_name
                 train=$<TARGET_FILE:stylemotion-train>:kind
                 generate=$<TARGET_FILE:stylemotion-generate>:model
                 evaluate=$<TARGET_FILE:stylemotion-evaluate>:hfcrbm
                 render=$<TARGET_FILE:stylemotion-render>:fcrbm)

# The tree's layering (each folder's DEPS file; docs/design/layout.md), and the
# checker itself on small trees.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py
                 ${PROJECT_SOURCE_DIR})
add_test(NAME layering_checker_test
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_layers_test.py)
# No file over 700 lines and no function over 120 outside tests (issue 23).
add_test(NAME sizes
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_sizes.py
                 ${PROJECT_SOURCE_DIR})
add_test(NAME sizes_checker_test
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_sizes_test.py)

# The live browser viewer (viewer/: Node bridge + three.js page) against the real
# server binary, in headless Chromium through playwright-core (npm ci into viewer/
# on first use).
add_test(NAME viewer_browser
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viewer/viewer_test.sh
                 $<TARGET_FILE:stylemotion-server> ${PROJECT_SOURCE_DIR}/models/trained
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/viewer)
set_tests_properties(viewer_browser PROPERTIES TIMEOUT 120 LABELS "client;integration")

# The deployment files (docker/compose.yaml, Prometheus, Grafana, Kubernetes) against
# the real server: flags it has, metrics its /metrics serves (PyYAML: python3-yaml).
add_test(NAME deploy_files
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/deploy/deploy_files_test.py
                 $<TARGET_FILE:stylemotion-server> ${PROJECT_SOURCE_DIR}/models/trained
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/deploy_files)
set_tests_properties(deploy_files PROPERTIES TIMEOUT 120 LABELS "integration")
