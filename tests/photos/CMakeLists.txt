# Scenes from plain photographs (core/photos) against ground truth: synthetic scenes with known
# cameras (noise and JPEG applied), unit cases of each stage, and Merton College from photos alone.
sv_add_test(photos_synth_test SOURCES photo_synth_test.cc
            DEPS sv_photos sv_synth sv_pipeline sv_eval opencv_imgcodecs opencv_imgproc
            TIMEOUT 600)
sv_add_test(photos_unit_test SOURCES photo_unit_test.cc DEPS sv_photos opencv_imgcodecs opencv_imgproc)
sv_add_test(photos_merton_test SOURCES photo_merton_test.cc
            DEPS sv_pipeline sv_vgg sv_synth sv_server_testing opencv_imgcodecs opencv_imgproc
            TIMEOUT 900)
add_dependencies(photos_merton_test sparseview)
