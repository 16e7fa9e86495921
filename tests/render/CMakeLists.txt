# GL tests run on Mesa llvmpipe in CI, once per backend (EGL, OSMesa); a backend that is absent
# makes its cases skip with the reason. The convention cases need no GL. One program: CTest runs
# each case in a process of its own, so the cases share no GL state.
sv_add_test(render_test
  SOURCES gl_context_test.cc renderer_test.cc threads_test.cc gl_convention_test.cc overlay_test.cc
          hole_fill_test.cc
  DEPS sv_render opencv_imgproc)
