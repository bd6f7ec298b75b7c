stylemotion_test(models_evaluation_motion_measures_test SOURCES motion_measures_test.cc
                 LIBS stylemotion_evaluation)
stylemotion_test(models_evaluation_style_classifier_test SOURCES style_classifier_test.cc
                 LIBS stylemotion_evaluation)
stylemotion_test(models_evaluation_judge_test SOURCES judge_test.cc LIBS stylemotion_evaluation)
stylemotion_test(models_evaluation_animation_blend_test SOURCES animation_blend_test.cc
                 LIBS stylemotion_evaluation)
stylemotion_test(models_evaluation_experiment_test SOURCES experiment_test.cc
                 LIBS stylemotion_evaluation nlohmann_json::nlohmann_json)
stylemotion_test(models_evaluation_weight_sweep_test SOURCES weight_sweep_test.cc
                 LIBS stylemotion_evaluation)
stylemotion_test(models_evaluation_pair_separation_test SOURCES pair_separation_test.cc
                 LIBS stylemotion_evaluation)

# The reduced experiment end to end (two styles, one seed) on the committed default
# models: model files -> JSON, markdown and heat maps.
set(eval_work_dir "${CMAKE_BINARY_DIR}/test_work/models_evaluation_tool_reduced")
file(MAKE_DIRECTORY "${eval_work_dir}")
add_test(NAME models_evaluation_tool_reduced
         COMMAND stylemotion-evaluate
                 --hfcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_hfcrbm.smm
                 --fcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_fcrbm.smm
                 --data_dir=${STYLEMOTION_DATA_DIR}
                 --styles=march,quickwalk --seeds=1
                 --json_out=reduced.json --markdown_out=reduced.md --heatmap_dir=.
                 --position_plot=positions.png
         WORKING_DIRECTORY "${eval_work_dir}")

# A bad generation setting is one clear line and a non-zero exit.
add_test(NAME models_evaluation_tool_rejects_bad_seed_position
         COMMAND stylemotion-evaluate --data_dir=${STYLEMOTION_DATA_DIR}
                 --seed_position=2)
set_tests_properties(models_evaluation_tool_rejects_bad_seed_position PROPERTIES
                     WILL_FAIL TRUE)
add_test(NAME models_evaluation_tool_names_a_bad_classifier_window
         COMMAND stylemotion-evaluate --data_dir=${STYLEMOTION_DATA_DIR}
                 --classifier_window_seconds=0)
set_tests_properties(models_evaluation_tool_names_a_bad_classifier_window PROPERTIES
                     PASS_REGULAR_EXPRESSION "--classifier_window_seconds = 0; must be in \\(0, --seconds = 10\\]")
# Outputs that cannot be written fail before the run, not after it.
add_test(NAME models_evaluation_tool_checks_outputs_first
         COMMAND stylemotion-evaluate --data_dir=${STYLEMOTION_DATA_DIR}
                 --json_out=/nonexistent/dir/results.json)
set_tests_properties(models_evaluation_tool_checks_outputs_first PROPERTIES
                     PASS_REGULAR_EXPRESSION "--json_out=/nonexistent/dir/: cannot write there")
add_test(NAME models_evaluation_tool_names_the_bad_seed_position
         COMMAND stylemotion-evaluate --data_dir=${STYLEMOTION_DATA_DIR}
                 --seed_position=2)
set_tests_properties(models_evaluation_tool_names_the_bad_seed_position PROPERTIES
                     PASS_REGULAR_EXPRESSION "GenerationSettings::seed_position = 2\\. Violated constraint: in \\[0, 1\\]")

# --gibbs_sweep end to end: two counts of a reduced experiment, a row per count
# and approach, and the plot; a count that is not one is named.
set(gibbs_sweep_work_dir "${CMAKE_BINARY_DIR}/test_work/models_evaluation_tool_gibbs_sweep")
file(MAKE_DIRECTORY "${gibbs_sweep_work_dir}")
add_test(NAME models_evaluation_tool_gibbs_sweep
         COMMAND stylemotion-evaluate
                 --hfcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_hfcrbm.smm
                 --fcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_fcrbm.smm
                 --data_dir=${STYLEMOTION_DATA_DIR} --styles=march,quickwalk --seeds=1
                 --approaches=hfcrbm_multipath --gibbs_sweep=2,5
                 --gibbs_sweep_plot=sweep.png --markdown_out=sweep.md
         WORKING_DIRECTORY "${gibbs_sweep_work_dir}")
set_tests_properties(models_evaluation_tool_gibbs_sweep PROPERTIES
                     PASS_REGULAR_EXPRESSION "\\| 5 \\| HFCRBM multi-path, served \\|")
add_test(NAME models_evaluation_tool_gibbs_sweep_checks_its_plot
         COMMAND ${CMAKE_COMMAND} -E cat ${gibbs_sweep_work_dir}/sweep.png)
set_tests_properties(models_evaluation_tool_gibbs_sweep_checks_its_plot PROPERTIES
                     DEPENDS models_evaluation_tool_gibbs_sweep PASS_REGULAR_EXPRESSION "PNG")
add_test(NAME models_evaluation_tool_names_a_bad_gibbs_count
         COMMAND stylemotion-evaluate --data_dir=${STYLEMOTION_DATA_DIR} --gibbs_sweep=5,x)
set_tests_properties(models_evaluation_tool_names_a_bad_gibbs_count PROPERTIES
                     PASS_REGULAR_EXPRESSION "--gibbs_sweep: 'x' is not a count")

# --posterior_pairs end to end: one pair, both plots written.
set(posterior_work_dir "${CMAKE_BINARY_DIR}/test_work/models_evaluation_tool_posteriors")
file(MAKE_DIRECTORY "${posterior_work_dir}")
add_test(NAME models_evaluation_tool_posteriors
         COMMAND ${CMAKE_COMMAND} -E rm -f posteriors_march_quickwalk_hfcrbm_multipath.png
                 posteriors_march_quickwalk_animation_blend.png
         WORKING_DIRECTORY "${posterior_work_dir}")
add_test(NAME models_evaluation_tool_posteriors_run
         COMMAND stylemotion-evaluate
                 --hfcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_hfcrbm.smm
                 --fcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_fcrbm.smm
                 --data_dir=${STYLEMOTION_DATA_DIR}
                 --posterior_pairs=march:quickwalk --posterior_plot_dir=.
         WORKING_DIRECTORY "${posterior_work_dir}")
add_test(NAME models_evaluation_tool_posteriors_written
         COMMAND ${CMAKE_COMMAND} -E cat posteriors_march_quickwalk_hfcrbm_multipath.png
                 posteriors_march_quickwalk_animation_blend.png
         WORKING_DIRECTORY "${posterior_work_dir}")
set_tests_properties(models_evaluation_tool_posteriors PROPERTIES
                     FIXTURES_SETUP posterior_clean)
set_tests_properties(models_evaluation_tool_posteriors_run PROPERTIES
                     FIXTURES_REQUIRED posterior_clean FIXTURES_SETUP posterior_plots)
set_tests_properties(models_evaluation_tool_posteriors_written PROPERTIES
                     FIXTURES_REQUIRED posterior_plots)
add_test(NAME models_evaluation_tool_names_a_bad_posterior_pair
         COMMAND stylemotion-evaluate
                 --hfcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_hfcrbm.smm
                 --fcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_fcrbm.smm
                 --data_dir=${STYLEMOTION_DATA_DIR}
                 --posterior_pairs=march:tango --posterior_plot_dir=.
         WORKING_DIRECTORY "${posterior_work_dir}")
set_tests_properties(models_evaluation_tool_names_a_bad_posterior_pair PROPERTIES
                     PASS_REGULAR_EXPRESSION "'march:tango' is not two different known styles")

# --posterior_pairs without a plot folder: the separation table alone.
add_test(NAME models_evaluation_tool_pair_separation
         COMMAND stylemotion-evaluate
                 --hfcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_hfcrbm.smm
                 --fcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_fcrbm.smm
                 --data_dir=${STYLEMOTION_DATA_DIR}
                 --posterior_pairs=march:quickwalk,quickwalk:march)
set_tests_properties(models_evaluation_tool_pair_separation PROPERTIES
                     PASS_REGULAR_EXPRESSION "\\| animation_blend \\| 2 \\| [0-9.]+ \\| [0-9.]+ \\| [0-9.]+ \\| [0-2] \\|")

# --bottom_reconstruction: the seed clips through the reduced CRBM alone.
add_test(NAME models_evaluation_tool_bottom_reconstruction
         COMMAND stylemotion-evaluate
                 --hfcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_hfcrbm.smm
                 --fcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_fcrbm.smm
                 --data_dir=${STYLEMOTION_DATA_DIR} --bottom_reconstruction)
set_tests_properties(models_evaluation_tool_bottom_reconstruction PROPERTIES
                     PASS_REGULAR_EXPRESSION "\\| quickwalk \\| [0-9]+ \\| [0-9.]+ \\| [0-9.]+ \\| [0-9.]+x \\| [0-9.]+ \\| [0-9.]+ \\| [0-9.]+ \\|")
add_test(NAME models_evaluation_tool_bottom_reconstruction_needs_an_hfcrbm
         COMMAND stylemotion-evaluate
                 --hfcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_fcrbm.smm
                 --fcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_fcrbm.smm
                 --data_dir=${STYLEMOTION_DATA_DIR} --bottom_reconstruction)
set_tests_properties(models_evaluation_tool_bottom_reconstruction_needs_an_hfcrbm PROPERTIES
                     PASS_REGULAR_EXPRESSION "--hfcrbm is a fcrbm and --fcrbm a fcrbm model; pass one of each")

# Judge v2's gates (issue 21): real motion passes, motion lacking what a
# criterion checks fails it. Their figures are in docs/EVALUATION.md.
stylemotion_test(models_evaluation_judge_gates_test SOURCES judge_gates_test.cc
                 LIBS stylemotion_evaluation)

# How the real clips start and stop (issue 24's stop and start, real side).
stylemotion_test(models_evaluation_stop_start_test SOURCES stop_start_test.cc
                 LIBS stylemotion_evaluation)

# The served march+quickwalk blend walks and goes straight (issue 22).
stylemotion_test(models_evaluation_served_blend_test SOURCES served_blend_test.cc
                 LIBS stylemotion_evaluation)

# --weight_plot end to end: both plots written; a bad pair is named.
set(weight_plot_dir "${CMAKE_BINARY_DIR}/test_work/models_evaluation_tool_weight_plot")
file(MAKE_DIRECTORY "${weight_plot_dir}")
add_test(NAME models_evaluation_tool_weight_plot
         COMMAND stylemotion-evaluate
                 --hfcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_hfcrbm.smm
                 --fcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_fcrbm.smm
                 --data_dir=${STYLEMOTION_DATA_DIR} --gibbs_iterations=10
                 --weight_plot=w
         WORKING_DIRECTORY "${weight_plot_dir}")
set_tests_properties(models_evaluation_tool_weight_plot PROPERTIES
                     PASS_REGULAR_EXPRESSION "wrote w_net_speed.png.*wrote w_ankle_lift.png")
add_test(NAME models_evaluation_tool_names_a_bad_weight_plot_pair
         COMMAND stylemotion-evaluate
                 --hfcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_hfcrbm.smm
                 --fcrbm=${PROJECT_SOURCE_DIR}/models/trained/default_fcrbm.smm
                 --data_dir=${STYLEMOTION_DATA_DIR} --weight_plot=w --weight_plot_pair=march:march
         WORKING_DIRECTORY "${weight_plot_dir}")
set_tests_properties(models_evaluation_tool_names_a_bad_weight_plot_pair PROPERTIES
                     PASS_REGULAR_EXPRESSION "'march:march' is not two different known styles")
