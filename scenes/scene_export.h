// Writing scenes for other tools: OBJ and PLY through OpenMesh's writers, NFF through nff.h.
#pragma once

#include <string>

#include "core/scene.h"

namespace rb {

/// Writes `scene` as obj, ply or nff. OBJ and PLY have no spheres: those become UV spheres of
/// 24 x 12 quads (and the function says how many in its return value); moving scenes are
/// written at time 0. Throws InputError for an unknown format, runtime_error when writing fails.
size_t export_scene(const Scene& scene, const std::string& format, const std::string& path);

}  // namespace rb
