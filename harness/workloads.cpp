#include "workloads.h"

#include <filesystem>
#include <thread>

#include "core/random.h"
#include "ray_file.h"
#include "ray_generators.h"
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
    return camera_rays(*scene.camera, int(p.get_int("width")), int(p.get_int("height")));
}

// The primary hits, found with the reference BVH (bit-identical to brute force).
std::vector<SurfacePoint> primary_hits(const Scene& scene, const Params& p) {
    const std::vector<Ray> rays = primary_rays(scene, p);
    CreatedAccelerator bvh = create_accelerator("bvh");
    MemoryBudget budget;
    const int threads = int(std::max(1u, std::thread::hardware_concurrency()));
    bvh.accel->build({scene, budget, threads});
    return surface_points(scene, rays, *bvh.accel, threads);
}

const WorkloadInfo& find_workload(const std::string& name) {
    for (const WorkloadInfo& w : workload_registry())
        if (w.name == name) return w;
    std::string known;
    for (const WorkloadInfo& w : workload_registry()) known += " " + w.name;
    throw InputError("unknown workload '" + name + "'; known:" + known);
}

}  // namespace

const std::vector<WorkloadInfo>& workload_registry() {
    static const std::vector<WorkloadInfo> table = [] {
        ParamSchema shadow = image_schema();
        shadow.push_back({"light", ParamType::Int, "0", "the light: point lights first, then area lights (their centres)", {}, 0, 1e6});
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
    if (info.name == "primary") {
        set.rays = primary_rays(scene, params);
    } else if (info.name == "shadow") {
        // Point lights first, then the centres of area lights.
        std::vector<Vec3f> targets;
        for (const PointLight& l : scene.lights) targets.push_back(l.position);
        for (const AreaLight& a : scene.area_lights)
            targets.push_back(a.shape == AreaLight::Shape::Quad ? a.corner + (a.edge1 + a.edge2) * 0.5f : a.center);
        const size_t light = size_t(params.get_int("light"));
        if (light >= targets.size())
            throw InputError("workload 'shadow': the scene has " + std::to_string(targets.size()) +
                             " lights; light=" + std::to_string(light) + " does not exist");
        set.rays = shadow_rays(primary_hits(scene, params), targets[light]);
    } else if (info.name == "diffuse") {
        set.rays = diffuse_rays(primary_hits(scene, params), stream);
    } else {
        const Bounds3f box = scene.bounds().empty() ? Bounds3f({0, 0, 0}, {1, 1, 1}) : scene.bounds();
        set.rays = random_rays(box, size_t(params.get_int("n")), scene.has_motion(), stream);
    }
    if (!cached.empty()) {
        std::filesystem::create_directories(cache_dir);
        write_rays_binary(cached, set.rays);
    }
    return set;
}

}  // namespace rb
