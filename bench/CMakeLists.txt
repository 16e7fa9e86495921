# Benchmarks (Google Benchmark binaries and table commands) land in build/bin/.
# Speed and accuracy targets live here, not in timed unit tests.

# Transfer engine (issue 3): speed (Google Benchmark) and the accuracy table.
sv_add_benchmark(sv_transfer_bench SOURCES transfer_bench.cc DEPS sv_transfer sv_transfer_eval sv_synth)
add_executable(sv_transfer_accuracy transfer_accuracy.cc)
target_link_libraries(sv_transfer_accuracy PRIVATE sv_transfer sv_transfer_eval sv_synth CLI11::CLI11 sv_warnings)

# Renderer and codecs (issue 5): draw / readback / encode per stage; bench/gpu_bench.sh runs it on
# an NVIDIA GPU through EGL.
sv_add_benchmark(sv_render_bench SOURCES render_bench.cc
  DEPS sv_render sv_codec opencv_imgproc opencv_imgcodecs)
target_compile_definitions(sv_render_bench PRIVATE SV_DEFAULT_DATA_DIR="${SPARSEVIEW_DATA}")

# Tessellation and occlusion (issue 4): CDT per view, order + cull per request, re-sort.
sv_add_benchmark(sv_mesh_bench SOURCES mesh_bench.cc DEPS sv_mesh)

# Scene load precomputation (issues 12, 16): every set of views' meshes of a whole scene.
sv_add_benchmark(sv_load_bench SOURCES load_bench.cc DEPS sv_pipeline sv_synth)

# The whole request chain (issue 5): per-stage times on real plans (synthetic house, Merton).
add_executable(sv_pipeline_bench pipeline_bench.cc)
target_link_libraries(sv_pipeline_bench PRIVATE sv_pipeline sv_synth sv_vgg sv_matching
                      CLI11::CLI11 sv_warnings)
target_compile_definitions(sv_pipeline_bench PRIVATE SV_DEFAULT_DATA_DIR="${SPARSEVIEW_DATA}")

# What no source sees in a leave-one-out view of a synthetic scene (issue 12): the bound on what
# any composition of the sources can draw there.
add_executable(sv_unseen_surface unseen_surface.cc)
target_link_libraries(sv_unseen_surface PRIVATE sv_synth sv_eval opencv_imgproc opencv_imgcodecs
                      CLI11::CLI11 sv_warnings)

# Speed against error (issue 17): every transfer method, render setting and peer on one
# leave-one-out request per scene, timed and scored; bench/speed_vs_error.sh runs it and draws the
# Pareto plot, with the numerical-stability table of sv_transfer_stability.
add_executable(sv_speed_vs_error speed_vs_error.cc)
target_link_libraries(sv_speed_vs_error PRIVATE sv_eval sv_pipeline sv_transfer_eval opencv_calib3d
                      opencv_imgproc CLI11::CLI11 sv_warnings)
add_executable(sv_transfer_stability transfer_stability.cc)
target_link_libraries(sv_transfer_stability PRIVATE sv_transfer sv_transfer_eval sv_synth
                      CLI11::CLI11 sv_warnings)
