#include <exception>
#include <iostream>

#include "core/util/error.h"
#include "server/commands.h"

namespace sv::cli {

int Run(int argc, char** argv) {
  CLI::App app{
      "sparseview: novel views of a piecewise-planar scene from a few uncalibrated photographs"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "sparseview 0.1.0");
  AddImportCommand(app);
  AddSynthCommand(app);
  AddInfoCommand(app);
  AddTransferCommand(app);
  AddRenderCommand(app);
  AddSeedsCommand(app);
  AddServeCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // Prints help or the parse error.
    return code == 0 ? kExitOk : kExitBadInput;
  } catch (const InputError& e) {
    std::cerr << "sparseview: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "sparseview: internal error: " << e.what() << "\n";
    return kExitInternal;
  }
  return kExitOk;
}

}  // namespace sv::cli
