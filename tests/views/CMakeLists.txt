# View specifications, self-calibration and camera paths against synthetic ground truth, and the
# views rendered through the pipeline (GL) and on Merton against its true cameras.
sv_add_test(views_test SOURCES self_calibration_test.cc view_seeds_test.cc view_render_test.cc
            DEPS sv_views sv_eval sv_pipeline sv_synth opencv_imgcodecs opencv_calib3d
            TIMEOUT 300)
