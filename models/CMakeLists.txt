# models/base: absl-only helpers every target uses.
add_library(stylemotion_base INTERFACE)
target_include_directories(stylemotion_base INTERFACE ${PROJECT_SOURCE_DIR})
# The version --version prints (models/base/program_usage.h).
configure_file(base/version.h.in ${PROJECT_BINARY_DIR}/models/base/version.h @ONLY)
target_include_directories(stylemotion_base INTERFACE ${PROJECT_BINARY_DIR})
target_link_libraries(stylemotion_base INTERFACE absl::status absl::statusor absl::strings
                      absl::str_format absl::time)

# models/base/pem_files.h: TLS files checked with OpenSSL (libssl-dev comes with
# libgrpc-dev), for the server and the client tools; the model library does not link it.
find_package(OpenSSL REQUIRED)
add_library(stylemotion_pem base/pem_files.cc)
target_link_libraries(stylemotion_pem PUBLIC stylemotion_base PRIVATE OpenSSL::SSL OpenSSL::Crypto)

# models/mocap: ASF/AMC/BVH I/O and forward kinematics.
add_subdirectory(mocap)

# models: preprocessing, the CRBM/FCRBM/HFCRBM math, the model file and generation. No
# gRPC, no training: the server links this and nothing else of models/.
add_library(stylemotion_models
  activation.cc
  batch_stepper.cc
  chain_batch.cc
  crbm_math.cc
  fcrbm_math.cc
  foot_contact.cc
  heading_hold.cc
  pose_smoothing.cc
  generator.cc
  interaction_cache.cc
  leg_ik.cc
  model.cc
  model_file.cc
  motion_metrics.cc
  packed_product.cc
  packed_weights.cc
  preprocessing.cc
  style_spec.cc
)
# The model file's schema; the generated header is "models/model_file.pb.h" and only
# model_file.cc includes it.
protobuf_generate(TARGET stylemotion_models LANGUAGE cpp
                  PROTOS ${CMAKE_CURRENT_SOURCE_DIR}/model_file.proto
                  PROTOC_OUT_DIR ${PROJECT_BINARY_DIR}/models)
target_include_directories(stylemotion_models PUBLIC ${PROJECT_BINARY_DIR})
find_package(ZLIB REQUIRED)  # crc32 of the model file's checksum trailer
target_link_libraries(stylemotion_models PRIVATE protobuf::libprotobuf ZLIB::ZLIB)
target_link_libraries(stylemotion_models PUBLIC stylemotion_mocap stylemotion_base Eigen3::Eigen)

# Training (contrastive divergence) and the training data from the CMU clips: the
# trainer, the evaluation and the tests. OpenMP lets Eigen's GEMMs use both cores while
# training only (ScopedEigenThreads); generation, in stylemotion_models, runs one thread
# per product.
find_package(OpenMP REQUIRED)
add_library(stylemotion_training training.cc training_data.cc)
target_link_libraries(stylemotion_training PUBLIC stylemotion_models PRIVATE OpenMP::OpenMP_CXX)

# Command-line tools.
add_executable(stylemotion-train tools/train_main.cc)
target_link_libraries(stylemotion-train PRIVATE stylemotion_training absl::flags absl::flags_parse
                      absl::flags_usage)
add_executable(stylemotion-generate tools/generate_main.cc)
target_link_libraries(stylemotion-generate PRIVATE stylemotion_models absl::flags absl::flags_parse
                      absl::flags_usage)

# Figures for docs/ (cairo); not linked by the server.
add_library(stylemotion_render render/plot.cc)
target_link_libraries(stylemotion_render PUBLIC stylemotion_mocap PRIVATE PkgConfig::CAIRO)
add_executable(stylemotion-render tools/render_main.cc)
target_link_libraries(stylemotion-render PRIVATE stylemotion_render stylemotion_models absl::flags
                      absl::flags_parse absl::flags_usage)
add_subdirectory(evaluation)
