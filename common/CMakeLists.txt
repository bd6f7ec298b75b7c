# common: absl-only helpers every target uses, the server and the client tools
# included (status macros, file writing, logging, flag errors, usage, version).
add_library(stylemotion_common INTERFACE)
target_include_directories(stylemotion_common INTERFACE ${PROJECT_SOURCE_DIR})
# The version --version prints (common/program_usage.h).
configure_file(version.h.in ${PROJECT_BINARY_DIR}/common/version.h @ONLY)
target_include_directories(stylemotion_common INTERFACE ${PROJECT_BINARY_DIR})
target_link_libraries(stylemotion_common INTERFACE absl::status absl::statusor absl::strings
                      absl::str_format absl::time)

# common/pem_files.h: TLS files checked with OpenSSL (libssl-dev comes with
# libgrpc-dev), for the server and the client tools; the model library does not link it.
find_package(OpenSSL REQUIRED)
add_library(stylemotion_pem pem_files.cc)
target_link_libraries(stylemotion_pem PUBLIC stylemotion_common PRIVATE OpenSSL::SSL OpenSSL::Crypto)
