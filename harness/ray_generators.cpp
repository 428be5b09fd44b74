#include "ray_generators.h"

#include <numbers>

#include "camera.h"
#include "core/random.h"
#include "trace.h"

namespace rb {

float surface_offset(const Vec3f& p) {
    const float scale = std::max({std::fabs(p.x), std::fabs(p.y), std::fabs(p.z), 1e-2f});
    return 1e-4f * scale;
}

std::vector<Ray> camera_rays(const CameraSpec& spec, int width, int height) {
    const PinholeCamera camera(spec, width, height);
    std::vector<Ray> rays;
    rays.reserve(size_t(width) * size_t(height));
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) rays.push_back(camera.ray(x, y));
    return rays;
}

std::vector<SurfacePoint> surface_points(const Scene& scene, std::span<const Ray> rays, const Accelerator& tracer,
                                         int threads) {
    const Answers answers = trace(tracer, rays, Query::Closest, threads);
    std::vector<SurfacePoint> points;
    for (size_t i = 0; i < rays.size(); ++i) {
        const Hit& hit = answers.hits[i];
        if (!hit.hit()) continue;
        const Ray& r = rays[i];
        Vec3f n = scene.normal(hit, r.time);
        if (dot(n, r.dir) > 0.0f) n = -n;
        points.push_back({r.org + r.dir * hit.t, n, r.time});
    }
    return points;
}

std::vector<Ray> shadow_rays(std::span<const SurfacePoint> points, const Vec3f& light) {
    std::vector<Ray> rays;
    for (const SurfacePoint& s : points) {
        Ray r;
        r.org = s.position + s.normal * surface_offset(s.position);
        const Vec3f to_light = light - r.org;
        r.tmax = length(to_light);
        if (!(r.tmax > 0.0f)) continue;
        r.dir = to_light / r.tmax;
        r.time = s.time;
        rays.push_back(r);
    }
    return rays;
}

std::vector<Ray> diffuse_rays(std::span<const SurfacePoint> points, uint64_t seed) {
    std::vector<Ray> rays;
    rays.reserve(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
        const SurfacePoint& s = points[i];
        ItemRandom rng(seed, i);
        // Cosine-weighted hemisphere (Malley's method: uniform disk, projected up).
        const float phi = 2.0f * std::numbers::pi_v<float> * rng.next();
        const float r2 = rng.next();
        const float r = std::sqrt(r2);
        Vec3f t, b;
        orthonormal_basis(s.normal, t, b);
        Ray ray;
        ray.org = s.position + s.normal * surface_offset(s.position);
        ray.dir = normalize(t * (r * std::cos(phi)) + b * (r * std::sin(phi)) +
                            s.normal * std::sqrt(std::max(0.0f, 1.0f - r2)));
        ray.time = s.time;
        rays.push_back(ray);
    }
    return rays;
}

std::vector<Ray> random_rays(const Bounds3f& box, size_t count, bool moving, uint64_t seed) {
    std::vector<Ray> rays(count);
    for (size_t i = 0; i < count; ++i) {
        ItemRandom rng(seed, i);
        Ray& r = rays[i];
        r.org = box.lo + box.extent() * Vec3f(rng.next(), rng.next(), rng.next());
        const float z = 1.0f - 2.0f * rng.next(), phi = 2.0f * std::numbers::pi_v<float> * rng.next();
        const float s = std::sqrt(std::max(0.0f, 1.0f - z * z));
        r.dir = {s * std::cos(phi), s * std::sin(phi), z};
        r.time = moving ? rng.next() : 0.0f;
    }
    return rays;
}

}  // namespace rb
