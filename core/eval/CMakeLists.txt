#Evaluation as part of the product(`sparseview eval`) : leave - one - out renders of a scene scored
#against its own photographs, and the contact sheet of render, photo and error.
sv_add_library(sv_eval SOURCES image_metrics.cc leave_one_out.cc DEPS sv_pipeline sv_render sv_scene
                   sv_util Eigen3::Eigen nlohmann_json::nlohmann_json opencv_core PRIVATE_DEPS
                       opencv_imgproc)
