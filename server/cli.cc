#include <exception>
#include <iostream>

#include "core/util/error.h"
#include "server/commands.h"

namespace sv::cli {

void ParseSizeOption(const std::string& s, int* w, int* h) {
  const auto x = s.find('x');
  auto bad = [&] {
    return InputError("--size: \"" + s + "\" is not WIDTHxHEIGHT in pixels (for example 768x576)",
                      "size");
  };
  if (x == std::string::npos || x == 0 || x + 1 >= s.size()) throw bad();
  for (size_t i = 0; i < s.size(); ++i)
    if (i != x && (s[i] < '0' || s[i] > '9')) throw bad();
  if (x > 6 || s.size() - x - 1 > 6) throw bad();  // Keeps stoi in range; limits come next.
  *w = std::stoi(s.substr(0, x));
  *h = std::stoi(s.substr(x + 1));
}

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
  AddEvalCommand(app);
  AddServeCommand(app);
  AddMovieCommand(app);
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
