// settle3d validate: check a scene file and print a one-line summary.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli_checks.h"
#include "cli_parse.h"
#include "command.h"
#include "settle3d/errors.h"
#include "settle3d/scene.h"

namespace s3d::cli {
namespace {

namespace fs = std::filesystem;

int validate(const std::string& path) {
  const s3d::Scene scene = s3d::load_scene(path);
  std::size_t fractions = 0;
  for (const auto& g : scene.grains) fractions += g.fractions.size();
  std::cout << path << ": ok (" << scene.grains.size() << " grain type(s), " << fractions
            << " size class(es)" << (scene.layers.size() > 1 ? " in " + std::to_string(scene.layers.size()) + " layers" : "")
            << ", box " << scene.box_size[0] << " x " << scene.box_size[1] << " x "
            << scene.box_size[2] << " mm, refinement " << scene.refinement << ")\n";
  return 0;
}

}  // namespace

Command add_validate_command(CLI::App& app) {
  auto scene = std::make_shared<std::string>();
  CLI::App* validate = app.add_subcommand("validate", "check a scene file and exit");
  validate->add_option("scene", *scene, "scene file (TOML)")->required();

  return {validate, [scene] { return s3d::cli::validate(*scene); }};
}

}  // namespace s3d::cli
