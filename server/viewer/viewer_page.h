// The browser viewer served at GET / (issue 14): one HTML page with its style sheet and script
// inlined, built from server/viewer/{index.html,viewer.css,viewer.js} by embed_viewer.cmake. It
// navigates a scene through the view specifications of POST /v1/scenes/{name}/render (between two
// views, direct or rectified view morphing, the paper's sections 5-6; blends; an orbiting
// self-calibrated camera, section 7), keeps the view in the URL fragment and exports keyframe
// paths as MP4 through POST /v1/scenes/{name}/movie.
#pragma once

#include <string_view>

namespace sv::server {

// The page (UTF-8 HTML), valid for the life of the program.
std::string_view ViewerPage();

}  // namespace sv::server
