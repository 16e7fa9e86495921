# Fly-by movies: camera paths rendered frame by frame through the pipeline and encoded as H.264 in
# MP4 with FFmpeg's libraries (Debian's libavcodec, libavformat, libswscale; x264 encoder).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil libswscale)
sv_add_library(sv_movie
  SOURCES mp4.cc movie.cc
  DEPS sv_views sv_pipeline sv_render sv_scene sv_util nlohmann_json::nlohmann_json opencv_core
  PRIVATE_DEPS PkgConfig::LIBAV opencv_imgproc)
