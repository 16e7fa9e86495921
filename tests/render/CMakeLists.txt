# GL tests run on Mesa llvmpipe in CI, once per backend (EGL, OSMesa); a backend that is absent
# makes its cases skip with the reason. The convention test needs no GL.
sv_add_test(render_gl_context_test SOURCES gl_context_test.cc DEPS sv_render)
sv_add_test(render_renderer_test SOURCES renderer_test.cc DEPS sv_render opencv_imgproc)
sv_add_test(render_threads_test SOURCES threads_test.cc DEPS sv_render)
sv_add_test(render_convention_test SOURCES gl_convention_test.cc DEPS sv_render)
sv_add_test(render_overlay_test SOURCES overlay_test.cc DEPS sv_render opencv_imgproc)
sv_add_test(render_hole_fill_test SOURCES hole_fill_test.cc DEPS sv_render)
