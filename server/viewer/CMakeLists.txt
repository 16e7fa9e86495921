# The browser viewer (issue 14) served at GET /: index.html, viewer.css and viewer.js are edited as
# files and joined into one page at build time (embed_viewer.cmake inlines the style sheet and the
# script, then writes the page as a byte array into viewer_page.cc), so the binary serves it with no
# files beside it and the page loads no external scripts.
set(SV_VIEWER_FILES ${CMAKE_CURRENT_SOURCE_DIR}/index.html ${CMAKE_CURRENT_SOURCE_DIR}/viewer.css
                    ${CMAKE_CURRENT_SOURCE_DIR}/viewer.js)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cc
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
          -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cc
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_viewer.cmake
  DEPENDS ${SV_VIEWER_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_viewer.cmake
  COMMENT "Embedding the browser viewer (server/viewer) into viewer_page.cc"
  VERBATIM)
sv_add_library(sv_viewer SOURCES ${CMAKE_CURRENT_BINARY_DIR}/viewer_page.cc)
