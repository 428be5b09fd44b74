// Assembles a Scene while keeping its group hierarchy in pre-order: a group opened with
// begin_group() owns every primitive added until its end_group(). Primitives take the current
// material.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/scene.h"
#include "transform.h"

namespace rb {

class SceneBuilder {
public:
    explicit SceneBuilder(std::string name);

    void begin_group(std::string name);
    void end_group();

    uint32_t add_material(const Material& m);
    void use_material(uint32_t id) { material_ = id; }

    /// Adds a vertex, optionally moving to `at_time1` at time 1.
    uint32_t add_vertex(const Vec3f& p, std::optional<Vec3f> at_time1 = std::nullopt);
    void add_triangle(uint32_t a, uint32_t b, uint32_t c);
    void add_triangle(const Vec3f& a, const Vec3f& b, const Vec3f& c) {
        add_triangle(add_vertex(a), add_vertex(b), add_vertex(c));
    }
    /// A planar quad a b c d as two triangles.
    void add_quad(const Vec3f& a, const Vec3f& b, const Vec3f& c, const Vec3f& d);
    void add_sphere(const Vec3f& center, float radius, std::optional<Vec3f> center_t1 = std::nullopt);

    /// Copies another scene into the current group: its geometry transformed by `xf`, its
    /// groups nested below, its materials (or `material` for everything), and with
    /// `motion` added to every position at time 1. Throws InputError for spheres under a
    /// transform that is not a similarity.
    void append(const Scene& src, const Affine& xf, std::optional<uint32_t> material = std::nullopt,
                std::optional<Vec3f> motion = std::nullopt);

    /// Adds to a count of source primitives (see Scene::source_counts).
    void count(const std::string& kind, uint64_t n);

    uint32_t num_vertices() const { return uint32_t(scene_.positions.size()); }
    Scene& scene() { return scene_; }

    /// Closes every open group and validates the scene (Scene::finalize).
    Scene finish();

private:
    void append_group(const Scene& src, uint32_t g, const Affine& xf, float scale, std::optional<uint32_t> material,
                      const std::vector<uint32_t>& material_map, std::optional<Vec3f> motion,
                      const std::vector<uint32_t>& vertex_map);

    Scene scene_;
    std::vector<uint32_t> open_;
    uint32_t material_ = 0;
};

}  // namespace rb
