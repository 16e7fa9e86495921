sv_add_test(codec_test SOURCES codec_test.cc image_file_test.cc DEPS sv_codec opencv_imgcodecs opencv_imgproc ${SV_TURBOJPEG})
