# models/mocap: ASF/AMC/BVH I/O and forward kinematics.
add_subdirectory(mocap)

# models: preprocessing, the CRBM/FCRBM/HFCRBM math, the model file and generation. No
# gRPC, no training: the server links this and nothing else of models/.
add_library(stylemotion_models
  math/activation.cc
  math/crbm_math.cc
  math/fcrbm_math.cc
  math/interaction_cache.cc
  math/packed_product.cc
  math/packed_weights.cc
  motion/foot_contact.cc
  motion/heading_hold.cc
  motion/leg_ik.cc
  motion/pose_smoothing.cc
  motion/steering.cc
  motion/stop_start_blend.cc
  motion/preprocessing.cc
  model/model.cc
  model/gibbs_count.cc
  model/style_spec.cc
  io/model_checks.cc
  io/model_codec.cc
  io/model_file.cc
  generate/batch_stepper.cc
  generate/chain_batch.cc
  generate/generator.cc
  generate/locomotion_control.cc
)
# The model file's schema; the generated header is "models/io/model_file.pb.h" and only
# model_file.cc includes it.
protobuf_generate(TARGET stylemotion_models LANGUAGE cpp
                  PROTOS ${CMAKE_CURRENT_SOURCE_DIR}/io/model_file.proto
                  PROTOC_OUT_DIR ${PROJECT_BINARY_DIR}/models)
target_include_directories(stylemotion_models PUBLIC ${PROJECT_BINARY_DIR}
                           PRIVATE ${PROJECT_BINARY_DIR}/models)
find_package(ZLIB REQUIRED)  # crc32 of the model file's checksum trailer
target_link_libraries(stylemotion_models PRIVATE protobuf::libprotobuf ZLIB::ZLIB)
target_link_libraries(stylemotion_models PUBLIC stylemotion_mocap stylemotion_common Eigen3::Eigen)

# Training (contrastive divergence) and the training data from the CMU clips: the
# trainer, the evaluation and the tests. OpenMP lets Eigen's GEMMs use both cores while
# training only (ScopedEigenThreads); generation, in stylemotion_models, runs one thread
# per product.
find_package(OpenMP REQUIRED)
add_library(stylemotion_training train/training.cc train/training_data.cc)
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
