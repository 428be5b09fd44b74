// The ray generators behind the workloads: pure functions of the scene, the seed and, for
// secondary rays, the surface points a reference tracer found. workloads.cpp maps specs to them.
#pragma once

#include <span>
#include <vector>

#include "core/accelerator.h"

namespace rb {

/// A surface point hit by a ray, with the normal facing the side the ray came from.
struct SurfacePoint {
    Vec3f position, normal;
    float time = 0.0f;
};

/// Pinhole rays through pixel centres, row by row from the top.
std::vector<Ray> camera_rays(const CameraSpec& camera, int width, int height);

/// Where `rays` hit, traced with `tracer` (misses are left out).
std::vector<SurfacePoint> surface_points(const Scene& scene, std::span<const Ray> rays, const Accelerator& tracer,
                                         int threads);

/// From each point to a point light (segments ending at the light).
std::vector<Ray> shadow_rays(std::span<const SurfacePoint> points, const Vec3f& light);

/// One cosine-weighted direction about each point's normal.
std::vector<Ray> diffuse_rays(std::span<const SurfacePoint> points, uint64_t seed);

/// Origins uniform in `box`, directions uniform on the sphere; times uniform in [0, 1] when
/// `moving`.
std::vector<Ray> random_rays(const Bounds3f& box, size_t count, bool moving, uint64_t seed);

/// The offset along the normal that lifts a secondary ray's origin off the surface it starts
/// on: relative to the magnitude of the coordinates, where float spacing grows.
float surface_offset(const Vec3f& p);

}  // namespace rb
