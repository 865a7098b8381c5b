// What `mesh` and `export --format poly` do when TetGen cannot mesh a pack.
#pragma once

#include <cstdio>
#include <optional>
#include <stdexcept>

#include "settle3d/errors.h"
#include "settle3d/mesh.h"

namespace s3d::cli {

// A pack TetGen could not mesh is not a user's mistake (exit 2) nor an internal error: exit 1 with
// what each attempt ran into and what may help (the message of mesh_pack).
template <class Mesh>
std::optional<s3d::MeshResult> mesh_or_say_why(Mesh mesh) {
  try {
    return mesh();
  } catch (const s3d::InputError&) {
    throw;
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "settle3d: %s\n", e.what());
    return std::nullopt;
  }
}

}  // namespace s3d::cli
