add_test(NAME proto_other_language_generators
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_generators.sh
                 ${PROJECT_SOURCE_DIR}/proto ${CMAKE_CURRENT_BINARY_DIR})
