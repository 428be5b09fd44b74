// The "teapot in a stadium" (Haines, "Spline surface rendering, and what's wrong with octrees",
// Ray Tracing News 1(2), 1988): a small, finely tessellated object at the centre of a huge,
// coarsely detailed environment, which defeats structures that subdivide space uniformly.
#pragma once

#include "scene_builder.h"

namespace rb {

/// Appends an oval stadium centred on the origin, floor at z = 0, outer half-length `radius`:
/// a flat field (two triangles) and stands of stepped seating rows (a riser and a tread per
/// segment), as a group "stadium" with the field and eight sectors of stands. About
/// `triangles` triangles in all.
void append_stadium(SceneBuilder& builder, uint32_t triangles, float radius);

}  // namespace rb
