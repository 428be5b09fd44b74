// Stress scenes: each exposes a failure mode of some family of structures.
//   clusters   Gaussian clumps of small triangles in an empty box (uniform grids, midpoint splits)
//   slivers    long thin triangles crossing the scene (BVH overlap; spatial splits help)
//   overlap    many large, mutually overlapping triangles (every structure degrades)
//   instances  a field of copies of one object, flattened (repeated geometry, large N)
//   room       an empty room with one object in it (empty space around a dense spot)
// (The teapot in a stadium with a sweep of size ratios is teapot-stadium:ratio=...)
#pragma once

#include <functional>

#include "core/params.h"
#include "core/scene.h"

namespace rb {

Scene make_clusters(const Params& p);
Scene make_slivers(const Params& p);
Scene make_overlap(const Params& p);
/// `load_spec` makes the object to copy (any scene spec).
Scene make_instances(const Params& p, const std::function<Scene(const std::string&)>& load_spec);
Scene make_room(const Params& p, const std::function<Scene(const std::string&)>& load_spec);

}  // namespace rb
