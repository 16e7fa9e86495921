// The sparseview executable's entry point, declared without the command-line library so that
// main.cc compiles in a fraction of a second (server/commands.h has the subcommands).
#pragma once

namespace sv::cli {

// Parses argv, runs the chosen subcommand, returns the process exit code (0 ok, 2 bad input,
// 1 internal error), printing "sparseview: error: ..." on stderr for failures.
int Run(int argc, char** argv);

}  // namespace sv::cli
