// Subcommands of the sparseview executable. Each Add*Command registers its options on `app` and
// a callback; callbacks throw sv::InputError for bad input (exit 2). RunCli maps exceptions to
// exit codes and messages in one place.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/scene/scene.h"
#include "core/views/view_spec.h"
#include "server/run.h"

namespace sv::cli {

void AddInfoCommand(CLI::App& app);
void AddImportCommand(CLI::App& app);
void AddSynthCommand(CLI::App& app);
void AddTransferCommand(CLI::App& app);
void AddRenderCommand(CLI::App& app);
void AddSeedsCommand(CLI::App& app);
void AddEvalCommand(CLI::App& app);
void AddServeCommand(CLI::App& app);
void AddMovieCommand(CLI::App& app);
// Subcommands of `sparseview import` (registered by AddImportCommand).
void AddImportPhotosCommand(CLI::App& import);
void AddImportColmapCommand(CLI::App& import);

// --size "WIDTHxHEIGHT" (digits only) -> width, height; InputError naming --size otherwise. The
// caller checks the range it accepts.
void ParseSizeOption(const std::string& text, int* width, int* height);

// A --view-spec file (server/view_files.cc): a view request {"width", "height", "view", "sources",
// "method"} or a bare view object; `sources`, when not empty, replaces the file's. InputError
// naming the file and the field.
views::ViewRequest ReadViewRequest(const std::string& file, const Scene& scene,
                                   const std::vector<int>& sources);
// Prints a view's validity report (sources and why, one-camera residual, warnings) on stdout.
void PrintViewReport(const nlohmann::json& report);

}  // namespace sv::cli
