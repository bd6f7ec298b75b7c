add_subdirectory(mocap)
stylemotion_test(models_crbm_math_test SOURCES crbm_math_test.cc LIBS stylemotion_training)
stylemotion_test(models_fcrbm_math_test SOURCES fcrbm_math_test.cc LIBS stylemotion_training)
stylemotion_test(models_preprocessing_test SOURCES preprocessing_test.cc LIBS stylemotion_training)
stylemotion_test(models_training_test SOURCES training_test.cc LIBS stylemotion_training)
stylemotion_test(models_generator_test SOURCES generator_test.cc LIBS stylemotion_training)
stylemotion_test(models_batch_stepper_test SOURCES batch_stepper_test.cc LIBS stylemotion_training)
stylemotion_test(models_foot_contact_test SOURCES foot_contact_test.cc LIBS stylemotion_training)
stylemotion_test(models_pose_smoothing_test SOURCES pose_smoothing_test.cc LIBS stylemotion_training)
stylemotion_test(models_recorded_clip_test SOURCES recorded_clip_test.cc LIBS stylemotion_training)
stylemotion_test(models_chain_batch_test SOURCES chain_batch_test.cc LIBS stylemotion_training)
stylemotion_test(models_leg_ik_test SOURCES leg_ik_test.cc LIBS stylemotion_training)
stylemotion_test(models_rng_test SOURCES rng_test.cc LIBS stylemotion_training)
stylemotion_test(models_file_util_test SOURCES file_util_test.cc LIBS stylemotion_common)
stylemotion_test(models_packed_product_test SOURCES packed_product_test.cc LIBS stylemotion_training)
stylemotion_test(models_model_file_test SOURCES model_file_test.cc LIBS stylemotion_training protobuf::libprotobuf)

# Benchmarks (Google Benchmark). ctest runs each once, briefly, so they cannot rot; the
# figures in docs/PERFORMANCE.md come from full runs.
add_executable(generator_benchmark generator_benchmark.cc)
target_link_libraries(generator_benchmark PRIVATE stylemotion_training benchmark::benchmark)
target_include_directories(generator_benchmark PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(generator_benchmark PRIVATE
  STYLEMOTION_DEFAULT_MODELS_DIR="${PROJECT_SOURCE_DIR}/models/trained")
add_test(NAME models_generator_benchmark_smoke
         COMMAND generator_benchmark --benchmark_min_time=0.01 --benchmark_filter=gibbs:30/styles:2|FootContact)
find_package(OpenMP REQUIRED)
add_executable(batch_benchmark batch_benchmark.cc)
# OpenMP as in stylemotion_training (linked here), so Eigen::setNbThreads(1) keeps
# generation on one thread per product as in the server, which links no OpenMP.
target_link_libraries(batch_benchmark PRIVATE stylemotion_training benchmark::benchmark
                      OpenMP::OpenMP_CXX)
target_include_directories(batch_benchmark PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(batch_benchmark PRIVATE
  STYLEMOTION_DEFAULT_MODELS_DIR="${PROJECT_SOURCE_DIR}/models/trained")
add_test(NAME models_batch_benchmark_smoke
         COMMAND batch_benchmark --benchmark_min_time=0.01
                 --benchmark_filter=BM_BatchStep/hfcrbm_label/batch:8)
stylemotion_test(models_default_model_test SOURCES default_model_test.cc LIBS stylemotion_evaluation)
add_subdirectory(evaluation)
stylemotion_test(models_tools_test SOURCES tools_test.cc LIBS stylemotion_training)
stylemotion_test(models_render_plot_test SOURCES render_plot_test.cc LIBS stylemotion_render)
target_compile_definitions(models_tools_test PRIVATE
  STYLEMOTION_TRAIN_BINARY="$<TARGET_FILE:stylemotion-train>"
  STYLEMOTION_GENERATE_BINARY="$<TARGET_FILE:stylemotion-generate>"
  STYLEMOTION_RENDER_BINARY="$<TARGET_FILE:stylemotion-render>")
add_dependencies(models_tools_test stylemotion-train stylemotion-generate stylemotion-render)
stylemotion_test(models_steering_test SOURCES steering_test.cc LIBS stylemotion_evaluation)
# Stops and starts: the blend, and the default HFCRBM stopping at a point.
stylemotion_test(models_stop_start_test SOURCES stop_start_test.cc LIBS stylemotion_models)
