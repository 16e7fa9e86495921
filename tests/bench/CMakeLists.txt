# Benchmark commands (bench/; not a core module): the speed-against-error report of issue 17 run
# end to end on one small synthetic scene (bench/speed_vs_error.sh --quick), then its three files
# checked (every row has a time and an error, the peers are there, the table matches the JSON, the
# plot parses), and the check shown to reject broken reports. Label: report.
set(report_dir ${CMAKE_CURRENT_BINARY_DIR}/speed_vs_error_quick)
# From an empty directory, so that the check never sees the files of an earlier run.
add_test(NAME report_speed_vs_error_quick
  COMMAND bash -c "rm -rf \"$1\" && SPARSEVIEW_BUILD_DIR=\"$2\" bash \"$3\" --quick --out \"$1\""
          speed_vs_error ${report_dir} ${PROJECT_BINARY_DIR}
          ${PROJECT_SOURCE_DIR}/bench/speed_vs_error.sh)
# The check needs only the standard library (json, xml), any python3.
add_test(NAME report_speed_vs_error_check
  COMMAND python3 ${PROJECT_SOURCE_DIR}/bench/speed_vs_error.py --check ${report_dir})
add_test(NAME report_speed_vs_error_check_catches_mistakes
  COMMAND python3 ${PROJECT_SOURCE_DIR}/bench/speed_vs_error.py --self-test ${report_dir})
set_tests_properties(report_speed_vs_error_quick PROPERTIES
  FIXTURES_SETUP speed_vs_error_report LABELS report TIMEOUT 120)
set_tests_properties(report_speed_vs_error_check report_speed_vs_error_check_catches_mistakes
  PROPERTIES FIXTURES_REQUIRED speed_vs_error_report LABELS report TIMEOUT 60)

# Where a leave-one-out render's errors lie (bench/unseen_surface.cc --renders): the demo scene
# evaluated, then the attribution's per-view hull and gross share must be eval's own to the pixel
# (same hull, same gross count), and its class shares must add up to the whole. Label: report.
add_test(NAME report_unseen_surface_matches_eval
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/unseen_surface_matches_eval.sh ${PROJECT_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/unseen_surface)
set_tests_properties(report_unseen_surface_matches_eval PROPERTIES LABELS report TIMEOUT 180)
