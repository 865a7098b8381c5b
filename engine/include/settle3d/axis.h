// The box's axes, as sections and porosity profiles name them (y is vertical, paper axes).
#pragma once

namespace s3d {

enum class Axis : int { x = 0, y = 1, z = 2 };

}  // namespace s3d
