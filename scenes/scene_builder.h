// Assembles a Scene while keeping its group hierarchy in pre-order: a group opened with
// begin_group() owns every primitive added until its end_group().
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/scene.h"

namespace rb {

class SceneBuilder {
public:
    explicit SceneBuilder(std::string name) {
        scene_.name = name;
        begin_group(std::move(name));
    }

    void begin_group(std::string name) {
        const int32_t parent = open_.empty() ? -1 : int32_t(open_.back());
        open_.push_back(uint32_t(scene_.groups.size()));
        scene_.groups.push_back({std::move(name), parent, scene_.num_triangles(),
                                 scene_.num_triangles(), uint32_t(scene_.spheres.size()),
                                 uint32_t(scene_.spheres.size())});
    }
    void end_group() {
        Group& g = scene_.groups[open_.back()];
        g.tri_end = scene_.num_triangles();
        g.sphere_end = uint32_t(scene_.spheres.size());
        open_.pop_back();
    }

    /// Adds a vertex, optionally moving to `at_time1` at time 1.
    uint32_t add_vertex(const Vec3f& p, std::optional<Vec3f> at_time1 = std::nullopt) {
        if (at_time1 && scene_.positions_t1.empty()) scene_.positions_t1 = scene_.positions;
        scene_.positions.push_back(p);
        if (!scene_.positions_t1.empty()) scene_.positions_t1.push_back(at_time1.value_or(p));
        return uint32_t(scene_.positions.size() - 1);
    }
    void add_triangle(uint32_t a, uint32_t b, uint32_t c) { scene_.triangles.push_back({a, b, c}); }
    void add_triangle(const Vec3f& a, const Vec3f& b, const Vec3f& c) {
        add_triangle(add_vertex(a), add_vertex(b), add_vertex(c));
    }
    void add_sphere(const Vec3f& center, float radius, std::optional<Vec3f> center_t1 = std::nullopt) {
        if (center_t1 && scene_.sphere_centers_t1.empty()) {
            for (const Sphere& s : scene_.spheres) scene_.sphere_centers_t1.push_back(s.center);
        }
        scene_.spheres.push_back({center, radius});
        if (!scene_.sphere_centers_t1.empty())
            scene_.sphere_centers_t1.push_back(center_t1.value_or(center));
    }

    uint32_t num_vertices() const { return uint32_t(scene_.positions.size()); }
    Scene& scene() { return scene_; }

    /// Closes every open group and validates the scene (Scene::finalize).
    Scene finish() {
        while (!open_.empty()) end_group();
        scene_.finalize();
        return std::move(scene_);
    }

private:
    Scene scene_;
    std::vector<uint32_t> open_;
};

}  // namespace rb
