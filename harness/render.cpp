#include "render.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "image.h"
#include "ray_generators.h"
#include "registry.h"
#include "scene_registry.h"
#include "trace.h"

namespace rb {

namespace {

void write_heatmap(const std::vector<double>& values, int w, int h, const std::string& what,
                   const std::string& path) {
    const double top = std::max(1.0, *std::max_element(values.begin(), values.end()));
    constexpr int kPanel = 150;
    Image img(w + kPanel, h, Vec3f(1.0f));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) img.set(x, y, colormap(float(values[size_t(y) * w + x] / top)));

    // Colour bar: a vertical gradient with the scale's ends and middle labelled.
    const int bar_x = w + 20, bar_w = 24, bar_top = 56, bar_bottom = h - 20;
    img.text(w + 10, 10, what, Vec3f(0.0f), 2);
    img.text(w + 10, 28, "per pixel", Vec3f(0.0f), 2);
    for (int y = bar_top; y < bar_bottom; ++y)
        img.fill_rect(bar_x, y, bar_x + bar_w, y + 1, colormap(float(bar_bottom - 1 - y) / float(bar_bottom - 1 - bar_top)));
    for (int k = 0; k <= 4; ++k) {
        const int y = bar_bottom - 1 - (bar_bottom - 1 - bar_top) * k / 4;
        img.fill_rect(bar_x + bar_w, y, bar_x + bar_w + 6, y + 1, Vec3f(0.0f));
        char label[32];
        std::snprintf(label, sizeof label, "%.0f", top * k / 4);
        img.text(bar_x + bar_w + 10, y - 6, label, Vec3f(0.0f), 2);
    }
    img.write_png(path);
}

}  // namespace

int render(const RenderOptions& o) {
    if (!o.heatmap.empty() && o.heatmap != "nodes" && o.heatmap != "prims")
        throw InputError("--heatmap must be 'nodes' or 'prims', not '" + o.heatmap + "'");
    const int threads = o.threads > 0 ? o.threads : int(std::max(1u, std::thread::hardware_concurrency()));
    CreatedAccelerator accel = create_accelerator(o.accel);
    if (!o.heatmap.empty() && !(accel.accel->capabilities() & kCounters))
        throw InputError("accelerator '" + accel.name + "' reports no traversal counters, so it has no heatmap");
    LoadedScene loaded = load_scene(o.scene);
    const Scene& scene = loaded.scene;

    MemoryBudget budget;
    const auto t0 = std::chrono::steady_clock::now();
    accel.accel->build({scene, budget, threads});
    const auto t1 = std::chrono::steady_clock::now();

    const std::vector<Ray> rays = camera_rays(*scene.camera, o.width, o.height);
    double trace_ms = 0;
    const Answers answers = trace_timed(*accel.accel, rays, Query::Closest, threads, trace_ms);

    // Normals mapped to colours, flipped to face the camera.
    Image img(o.width, o.height, Vec3f(0.1f));
    for (int y = 0; y < o.height; ++y)
        for (int x = 0; x < o.width; ++x) {
            const size_t i = size_t(y) * o.width + x;
            const Hit& hit = answers.hits[i];
            if (!hit.hit()) continue;
            Vec3f n = scene.normal(hit, rays[i].time);
            if (dot(n, rays[i].dir) > 0) n = -n;
            img.set(x, y, (n + Vec3f(1.0f)) * 0.5f);
        }
    img.write_png(o.out);
    std::printf("%s: %s with %s, %dx%d, build %.1f ms, trace %.1f ms (%.2f Mrays/s)\n", o.out.c_str(),
                loaded.name.c_str(), accel.name.c_str(), o.width, o.height,
                std::chrono::duration<double, std::milli>(t1 - t0).count(), trace_ms,
                double(rays.size()) / (trace_ms * 1000.0));

    if (!o.heatmap.empty()) {
        std::vector<double> values(rays.size());
        tbb::task_arena arena(threads);
        arena.execute([&] {
            tbb::parallel_for(size_t(0), rays.size(), [&](size_t i) {
                TraversalCounters c;
                Hit h;
                accel.accel->closest_hit(std::span(&rays[i], 1), std::span(&h, 1), &c);
                values[i] = double(o.heatmap == "nodes" ? c.node_visits : c.prim_tests);
            });
        });
        std::string path = o.heatmap_out;
        if (path.empty()) {
            std::filesystem::path p(o.out);
            path = (p.parent_path() / (p.stem().string() + "-heatmap" + p.extension().string())).string();
        }
        write_heatmap(values, o.width, o.height, o.heatmap == "nodes" ? "node visits" : "prim tests", path);
        double sum = 0;
        for (double v : values) sum += v;
        std::printf("%s: %s per pixel, mean %.1f, max %.0f\n", path.c_str(),
                    o.heatmap == "nodes" ? "node visits" : "primitive tests", sum / double(values.size()),
                    *std::max_element(values.begin(), values.end()));
    }
    return 0;
}

}  // namespace rb
