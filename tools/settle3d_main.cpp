// settle3d command-line tool: one subcommand per file (command.h). Only the public engine API
// (engine/include/settle3d) is used here.
// Exit codes: 0 done, 2 bad input (scene file, command-line value, pack file), 1 internal failure,
// 130 interrupted.
#include <CLI/CLI.hpp>

#include <exception>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "command.h"
#include "settle3d/errors.h"
#include "settle3d/version.h"

namespace s3d::cli {

void prepare_output_dir(const std::filesystem::path& dir) {
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
    throw InputError(dir.string() + ": output path exists and is not a folder");
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir.string() + ": cannot create the output folder: " + ec.message());
}

}  // namespace s3d::cli

int main(int argc, char** argv) {
  CLI::App app{"settle3d: builds artificial porous rock grain by grain (Bloecher & Zimmermann 2008)"};
  app.set_version_flag("--version", std::string("settle3d ") + s3d::kVersion);
  app.require_subcommand(1);
  namespace cli = s3d::cli;
  const std::vector<cli::Command> commands = {
      cli::add_run_command(app),    cli::add_validate_command(app),   cli::add_analyze_command(app),
      cli::add_export_command(app), cli::add_render_command(app),     cli::add_mesh_command(app),
      cli::add_diagenesis_command(app), cli::add_properties_command(app)};

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "settle3d: error: " << e.what() << "\n(run 'settle3d --help' for usage)\n";
    return 2;
  }

  try {
    for (const cli::Command& c : commands)
      if (*c.app) return c.run();
  } catch (const s3d::InputError& e) {
    std::cerr << "settle3d: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "settle3d: internal error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
