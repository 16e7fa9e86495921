// Subcommands of the sparseview executable. Each Add*Command registers its options on `app` and
// a callback; callbacks throw sv::InputError for bad input (exit 2). RunCli maps exceptions to
// exit codes and messages in one place.
#pragma once

#include <CLI/CLI.hpp>

namespace sv::cli {

void AddInfoCommand(CLI::App& app);
void AddImportCommand(CLI::App& app);
void AddSynthCommand(CLI::App& app);
void AddTransferCommand(CLI::App& app);
void AddRenderCommand(CLI::App& app);
void AddSeedsCommand(CLI::App& app);
void AddEvalCommand(CLI::App& app);
void AddServeCommand(CLI::App& app);
// Subcommands of `sparseview import` (registered by AddImportCommand).
void AddImportPhotosCommand(CLI::App& import);
void AddImportColmapCommand(CLI::App& import);

// --size "WIDTHxHEIGHT" (digits only) -> width, height; InputError naming --size otherwise. The
// caller checks the range it accepts.
void ParseSizeOption(const std::string& text, int* width, int* height);

// Parses argv, runs the chosen subcommand, returns the process exit code (0 ok, 2 bad input,
// 1 internal error), printing "sparseview: error: ..." on stderr for failures.
int Run(int argc, char** argv);

}  // namespace sv::cli
