// Triangle meshes from OBJ, PLY, OFF and STL files, parsed by OpenMesh's readers.
#pragma once

#include <string>

#include "scene_builder.h"

namespace rb {

/// Whether a scene spec names a mesh file (by its extension).
bool is_mesh_path(const std::string& spec);

/// Loads every face of the file (polygons as triangle fans) into a validated scene. Before
/// OpenMesh reads anything, declared element counts are checked against the file size; after,
/// coordinates must be finite and indices in range. Errors are InputErrors naming the file and,
/// for ASCII files, the line.
Scene load_mesh(const std::string& path);

}  // namespace rb
