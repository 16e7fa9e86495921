# Scenes from plain photographs (core/photos) against ground truth: synthetic scenes with known
# cameras (noise and JPEG applied), unit cases of each stage, and Merton College from photos alone
# (runs the CLI).
sv_add_test(photos_test
  SOURCES photo_synth_test.cc photo_unit_test.cc photo_merton_test.cc
  DEPS sv_photos sv_synth sv_pipeline sv_eval sv_vgg sv_server_testing opencv_imgcodecs
       opencv_imgproc
  TIMEOUT 900)
