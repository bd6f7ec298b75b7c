# models/evaluation: the automatic judge of the paper's experiment and the tool that
# runs it (docs/EVALUATION.md). Not used by the server.
add_library(stylemotion_evaluation
  animation_blend.cc
  experiment.cc
  experiment_report.cc
  judge.cc
  style_cues.cc
  motion_measures.cc
  motion_metrics.cc
  pair_separation.cc
  real_clips.cc
  reconstruction.cc
  steering_course.cc
  stop_start.cc
  style_classifier.cc
  weight_sweep.cc
)
target_link_libraries(stylemotion_evaluation PUBLIC stylemotion_training Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json)

# Heat maps for docs/img (cairo), next to plot.cc in models/render.
add_library(stylemotion_render_heatmap ${PROJECT_SOURCE_DIR}/models/render/heatmap.cc)
target_link_libraries(stylemotion_render_heatmap PUBLIC stylemotion_common Eigen3::Eigen
                      PRIVATE PkgConfig::CAIRO)

add_executable(stylemotion-steer ${PROJECT_SOURCE_DIR}/models/tools/steer_main.cc)
target_link_libraries(stylemotion-steer PRIVATE stylemotion_evaluation stylemotion_render
                      absl::flags absl::flags_parse absl::flags_usage)
set_target_properties(stylemotion-steer PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${PROJECT_BINARY_DIR}/models)

add_executable(stylemotion-evaluate ${PROJECT_SOURCE_DIR}/models/tools/evaluate_main.cc
               ${PROJECT_SOURCE_DIR}/models/tools/evaluate_plots.cc
               ${PROJECT_SOURCE_DIR}/models/tools/evaluate_gibbs_sweep.cc)
target_link_libraries(stylemotion-evaluate PRIVATE stylemotion_evaluation
                      stylemotion_render_heatmap stylemotion_render absl::flags absl::flags_parse absl::flags_usage)
# Next to the other tools: build/models/stylemotion-evaluate.
set_target_properties(stylemotion-evaluate PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                      ${PROJECT_BINARY_DIR}/models)
