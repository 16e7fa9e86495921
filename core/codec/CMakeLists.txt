# Image encoders for the renderer's readback: PNG (alpha kept) and JPEG (over a background), through
# libpng / TurboJPEG directly, or OpenCV imgcodecs where a program registers it (the benchmark and
# tests: opencv_encoders.h); and the scene images' files (image_file.h), decoded and written with
# libpng, libjpeg-turbo and a PNM reader, so that the sparseview binary needs no imgcodecs (its
# runtime closure; README "Deploy"). opencv_encoders.o is only linked where it is called.
find_package(PNG REQUIRED)
# GLOBAL: the codec test encodes through TurboJPEG directly too (its reference encode).
find_package(libjpeg-turbo CONFIG QUIET GLOBAL)
if(TARGET libjpeg-turbo::turbojpeg)
  set(SV_TURBOJPEG libjpeg-turbo::turbojpeg CACHE INTERNAL "TurboJPEG's imported target")
else()
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET GLOBAL libturbojpeg)
  set(SV_TURBOJPEG PkgConfig::TURBOJPEG CACHE INTERNAL "TurboJPEG's imported target")
endif()
sv_add_library(sv_codec
  SOURCES codec.cc image_file.cc opencv_encoders.cc
  DEPS sv_util opencv_core
  PRIVATE_DEPS opencv_imgcodecs PNG::PNG ${SV_TURBOJPEG})
# One object per file even in a unity build: a program links opencv_encoders.o (and so imgcodecs)
# only when it calls it.
set_target_properties(sv_codec PROPERTIES UNITY_BUILD OFF)
