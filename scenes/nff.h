// Haines' Neutral File Format (NFF), the format of the SPD programs: view (v), background (b),
// point lights (l), materials (f), spheres (s), cones and cylinders (c), polygons (p) and
// polygonal patches (pp, whose normals raybench ignores).
#pragma once

#include <string>

#include "core/scene.h"

namespace rb {

/// Reads an NFF file. Cones become `cone_segments`-sided tubes, polygons are triangulated.
/// Throws InputError naming the file and line.
Scene read_nff(const std::string& path, int cone_segments = 8);

/// Writes the scene: spheres as "s", triangles as three-vertex polygons, materials as "f"
/// where they change, lights, camera and background. Floats are written with 9 significant
/// digits, so reading the file back gives exactly the same primitives.
void write_nff(const Scene& scene, const std::string& path);

}  // namespace rb
