#include "workloads.h"

#include <filesystem>
#include <numbers>
#include <thread>

#include "camera.h"
#include "core/random.h"
#include "ray_file.h"
#include "registry.h"

namespace rb {

namespace {

/// Part of every cache key: bump it whenever a generator's output changes.
constexpr uint64_t kGeneratorVersion = 1;

ParamSchema image_schema() {
    return {{"width", ParamType::Int, "512", "image width in pixels", {}, 1, 65536},
            {"height", ParamType::Int, "512", "image height in pixels", {}, 1, 65536}};
}

std::vector<Ray> primary_rays(const Scene& scene, const Params& p) {
    const int w = int(p.get_int("width")), h = int(p.get_int("height"));
    const PinholeCamera camera(*scene.camera, w, h);
    std::vector<Ray> rays;
    rays.reserve(size_t(w) * size_t(h));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) rays.push_back(camera.ray(x, y));
    return rays;
}

struct SurfacePoint {
    Vec3f position, normal;  ///< normal on the side the primary ray came from
    float time;
};

// The primary hits, found with the reference BVH.
std::vector<SurfacePoint> primary_hits(const Scene& scene, const Params& p) {
    const std::vector<Ray> rays = primary_rays(scene, p);
    CreatedAccelerator bvh = create_accelerator("bvh");
    MemoryBudget budget;
    const int threads = int(std::max(1u, std::thread::hardware_concurrency()));
    bvh.accel->build({scene, budget, threads});
    const Answers answers = trace(*bvh.accel, rays, Query::Closest, threads);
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

std::vector<Ray> shadow_rays(const Scene& scene, const Params& p) {
    const size_t light = size_t(p.get_int("light"));
    if (light >= scene.lights.size())
        throw InputError("workload 'shadow': scene has " + std::to_string(scene.lights.size()) +
                         " lights, light=" + std::to_string(light) + " does not exist");
    const Vec3f target = scene.lights[light].position;
    std::vector<Ray> rays;
    for (const SurfacePoint& s : primary_hits(scene, p)) {
        Ray r;
        r.org = s.position + s.normal * surface_offset(s.position);
        const Vec3f to_light = target - r.org;
        r.tmax = length(to_light);
        if (!(r.tmax > 0.0f)) continue;
        r.dir = to_light / r.tmax;
        r.time = s.time;
        rays.push_back(r);
    }
    return rays;
}

std::vector<Ray> diffuse_rays(const Scene& scene, const Params& p, uint64_t seed) {
    std::vector<Ray> rays;
    const std::vector<SurfacePoint> points = primary_hits(scene, p);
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

std::vector<Ray> random_rays(const Scene& scene, const Params& p, uint64_t seed) {
    const size_t n = size_t(p.get_int("n"));
    const Bounds3f box = scene.bounds().empty() ? Bounds3f({0, 0, 0}, {1, 1, 1}) : scene.bounds();
    std::vector<Ray> rays(n);
    for (size_t i = 0; i < n; ++i) {
        ItemRandom rng(seed, i);
        Ray& r = rays[i];
        r.org = box.lo + box.extent() * Vec3f(rng.next(), rng.next(), rng.next());
        const float z = 1.0f - 2.0f * rng.next(), phi = 2.0f * std::numbers::pi_v<float> * rng.next();
        const float s = std::sqrt(std::max(0.0f, 1.0f - z * z));
        r.dir = {s * std::cos(phi), s * std::sin(phi), z};
        r.time = scene.has_motion() ? rng.next() : 0.0f;
    }
    return rays;
}

const WorkloadInfo& find_workload(const std::string& name) {
    for (const WorkloadInfo& w : workload_registry())
        if (w.name == name) return w;
    std::string known;
    for (const WorkloadInfo& w : workload_registry()) known += " " + w.name;
    throw InputError("unknown workload '" + name + "'; known:" + known);
}

}  // namespace

float surface_offset(const Vec3f& p) {
    const float scale = std::max({std::fabs(p.x), std::fabs(p.y), std::fabs(p.z), 1e-2f});
    return 1e-4f * scale;
}

const std::vector<WorkloadInfo>& workload_registry() {
    static const std::vector<WorkloadInfo> table = [] {
        ParamSchema shadow = image_schema();
        shadow.push_back({"light", ParamType::Int, "0", "index of the scene's point light", {}, 0, 1e6});
        return std::vector<WorkloadInfo>{
            {"primary", "pinhole camera rays through pixel centres", image_schema(), Query::Closest},
            {"shadow", "from each primary hit to a point light (occlusion)", shadow, Query::Any},
            {"diffuse", "a cosine-weighted bounce from each primary hit", image_schema(), Query::Closest},
            {"random", "origins uniform in the scene box, uniform directions",
             {{"n", ParamType::Int, "100000", "rays", {}, 1, 1e10}}, Query::Closest},
            {"file", "rays from a CSV or binary ray file: file:PATH", {}, Query::Closest},
        };
    }();
    return table;
}

void check_workload_spec(const std::string& text) {
    const Spec spec = parse_spec(text);
    const WorkloadInfo& info = find_workload(spec.name);
    if (info.name == "file") {
        if (spec.args.empty()) throw InputError("workload 'file' needs a path: file:PATH");
        return;
    }
    Params(info.schema, spec.args, "workload '" + info.name + "'");
}

RaySet make_workload(const std::string& text, const Scene& scene, uint64_t seed,
                     const std::string& cache_dir) {
    const Spec spec = parse_spec(text);
    const WorkloadInfo& info = find_workload(spec.name);
    RaySet set;
    set.name = info.name;
    set.query = info.query;
    if (info.name == "file") {
        if (spec.args.empty()) throw InputError("workload 'file' needs a path: file:PATH");
        set.params = spec.args;
        set.rays = read_rays(spec.args);
        Fnv1a h;
        h.add(set.rays.data(), set.rays.size() * sizeof(Ray));
        set.hash = h.value();
        return set;
    }
    const Params params(info.schema, spec.args, "workload '" + info.name + "'");
    set.params = params.canonical();
    if (!scene.camera) throw std::logic_error("scene without a camera");

    Fnv1a h;
    h.add_value(kGeneratorVersion);
    h.add_value(scene.content_hash());
    h.add_string(set.name);
    h.add_string(set.params);
    h.add_value(seed);
    h.add_value(*scene.camera);
    for (const PointLight& l : scene.lights) h.add_value(l.position);
    set.hash = h.value();

    const std::string cached = cache_dir.empty() ? "" : cache_dir + "/" + hex64(set.hash) + ".rays";
    if (!cached.empty() && std::filesystem::exists(cached)) {
        set.rays = read_rays(cached);
        return set;
    }
    const uint64_t stream = mix64(seed ^ set.hash);
    if (info.name == "primary") set.rays = primary_rays(scene, params);
    else if (info.name == "shadow") set.rays = shadow_rays(scene, params);
    else if (info.name == "diffuse") set.rays = diffuse_rays(scene, params, stream);
    else set.rays = random_rays(scene, params, stream);
    if (!cached.empty()) {
        std::filesystem::create_directories(cache_dir);
        write_rays_binary(cached, set.rays);
    }
    return set;
}

}  // namespace rb
