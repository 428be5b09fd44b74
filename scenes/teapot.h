// Newell's teapot (1975), from its 32 bicubic Bezier patches (data/teapot.bpt, embedded into
// the binary at build time), tessellated at a chosen resolution.
#pragma once

#include "scene_builder.h"

namespace rb {

/// Grid resolution (quads per patch side) that gives about `triangles` triangles.
uint32_t teapot_resolution(uint32_t triangles);

/// Appends the teapot, Z up, standing on z = 0, scaled by `scale` about the origin, as a group
/// "teapot" with one child group per part (rim, body, handle, spout, lid, bottom). Each patch
/// becomes an n x n grid of quads split into two triangles. Rows that collapse to a point in
/// the data (the lid knob and bottom centre) yield zero-area triangles: kept by default, as a
/// real mesh would have them, or dropped as the SPD teapot generator does.
void append_teapot(SceneBuilder& builder, uint32_t resolution, float scale, bool drop_degenerate = false);

}  // namespace rb
