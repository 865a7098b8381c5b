// The subcommands of `settle3d`, one file each (tools/<name>_command.cpp): add_<name>_command
// registers the subcommand and its options on the app and returns what runs it once the command
// line is parsed; settle3d_main.cpp parses and calls the one given. Only the public engine API
// (engine/include/settle3d) is used under tools/.
#pragma once

#include <CLI/CLI.hpp>

#include <filesystem>
#include <functional>
#include <string>

namespace s3d::cli {

struct Command {
  CLI::App* app = nullptr;      // the subcommand (true once given)
  std::function<int()> run;     // its exit code: 0 done, 2 bad input (thrown InputError), 1, 130
};

Command add_run_command(CLI::App& app);
Command add_validate_command(CLI::App& app);
Command add_analyze_command(CLI::App& app);
Command add_export_command(CLI::App& app);
Command add_render_command(CLI::App& app);
Command add_mesh_command(CLI::App& app);
Command add_diagenesis_command(CLI::App& app);
Command add_properties_command(CLI::App& app);

// The folder a file goes into, created if missing; InputError when the path is a file.
void prepare_output_dir(const std::filesystem::path& dir);

// "3 files" / "1 file".
inline std::string count_files(std::size_t n) { return std::to_string(n) + (n == 1 ? " file" : " files"); }

}  // namespace s3d::cli
