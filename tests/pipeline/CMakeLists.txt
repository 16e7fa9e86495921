# The whole chain against ground truth (synthetic scenes, Merton) and `sparseview render`; the GL
# cases run once per backend (EGL, OSMesa) on Mesa llvmpipe in CI.
sv_add_test(pipeline_novel_view_test SOURCES novel_view_test.cc
            DEPS sv_pipeline sv_synth sv_mesh_testing opencv_imgproc opencv_imgcodecs)
sv_add_test(pipeline_real_data_test SOURCES real_data_test.cc
            DEPS sv_pipeline sv_synth sv_mesh_testing opencv_imgproc opencv_imgcodecs)
add_dependencies(pipeline_real_data_test sparseview)  # Imports Merton with `sparseview import`.
sv_add_test(pipeline_render_cli_test SOURCES render_cli_test.cc
            DEPS sv_synth opencv_imgcodecs nlohmann_json::nlohmann_json)
add_dependencies(pipeline_render_cli_test sparseview)
sv_add_test(pipeline_plan_visibility_test SOURCES plan_visibility_test.cc
            DEPS sv_pipeline sv_synth sv_mesh_testing opencv_imgproc opencv_imgcodecs)
