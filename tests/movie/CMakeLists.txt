# The MP4 writer against FFmpeg's decoder, the size limit, and a Merton fly-by by `sparseview
# movie` that Debian's Chromium plays (playwright-core from package.json, installed by
# deploy/install-deps.sh).
sv_add_test(movie_test SOURCES movie_test.cc
            DEPS sv_movie sv_server_testing nlohmann_json::nlohmann_json opencv_imgproc
            TIMEOUT 300)
