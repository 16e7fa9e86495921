sv_add_library(sv_util
  SOURCES error.cc fs.cc parallel.cc
  DEPS Threads::Threads)
