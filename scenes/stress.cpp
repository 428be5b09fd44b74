#include "stress.h"

#include <cmath>
#include <numbers>

#include "core/random.h"
#include "scene_builder.h"

namespace rb {

namespace {

Vec3f unit_cube(ItemRandom& r) { return {r.next(), r.next(), r.next()}; }

Vec3f gaussian3(ItemRandom& r) {
    auto g = [&] {
        const float u1 = std::max(r.next(), 1e-7f), u2 = r.next();
        return std::sqrt(-2.0f * std::log(u1)) * std::cos(2.0f * std::numbers::pi_v<float> * u2);
    };
    return {g(), g(), g()};
}

// A small random triangle around c.
void small_triangle(SceneBuilder& b, ItemRandom& r, const Vec3f& c, float size) {
    b.add_triangle(c + (unit_cube(r) - Vec3f(0.5f)) * size, c + (unit_cube(r) - Vec3f(0.5f)) * size,
                   c + (unit_cube(r) - Vec3f(0.5f)) * size);
}

}  // namespace

Scene make_clusters(const Params& p) {
    const auto n = uint64_t(p.get_int("n")), clusters = uint64_t(p.get_int("clusters"));
    const float sigma = float(p.get_float("sigma")), size = float(p.get_float("size"));
    const uint64_t seed = uint64_t(p.get_int("seed"));
    SceneBuilder b("clusters");
    for (uint64_t c = 0; c < clusters; ++c) {
        ItemRandom rc(seed ^ 0xc1u, c);
        const Vec3f centre = unit_cube(rc);
        b.begin_group("cluster-" + std::to_string(c));
        for (uint64_t i = c; i < n; i += clusters) {
            ItemRandom r(seed, i);
            small_triangle(b, r, centre + gaussian3(r) * sigma, size);
        }
        b.end_group();
    }
    b.count("triangles", n);
    return b.finish();
}

Scene make_slivers(const Params& p) {
    const auto n = uint64_t(p.get_int("n"));
    const float len = float(p.get_float("length")), width = float(p.get_float("width"));
    const uint64_t seed = uint64_t(p.get_int("seed"));
    SceneBuilder b("slivers");
    for (uint64_t i = 0; i < n; ++i) {
        ItemRandom r(seed, i);
        const Vec3f c = unit_cube(r);
        Vec3f d = normalize(gaussian3(r)), side = normalize(cross(d, gaussian3(r)));
        const Vec3f a = c - d * (0.5f * len), e = c + d * (0.5f * len);
        b.add_triangle(a, e, e + side * width);
    }
    b.count("triangles", n);
    return b.finish();
}

Scene make_overlap(const Params& p) {
    const auto n = uint64_t(p.get_int("n"));
    const float size = float(p.get_float("size"));
    const uint64_t seed = uint64_t(p.get_int("seed"));
    SceneBuilder b("overlap");
    for (uint64_t i = 0; i < n; ++i) {
        ItemRandom r(seed, i);
        small_triangle(b, r, Vec3f(0.5f) + (unit_cube(r) - Vec3f(0.5f)) * (1.0f - size), size);
    }
    b.count("triangles", n);
    return b.finish();
}

Scene make_instances(const Params& p, const std::function<Scene(const std::string&)>& load_spec) {
    const Scene object = load_spec(p.get("object"));
    const int nx = int(p.get_int("nx")), ny = int(p.get_int("ny"));
    const uint64_t seed = uint64_t(p.get_int("seed"));
    // Copies on a square lattice in the xy plane, one and a half object sizes apart, each turned
    // about z so that no two are the same in world space.
    const Bounds3f box = object.bounds();
    const float step = 1.5f * std::max(box.extent().x, box.extent().y);
    SceneBuilder b("instances");
    for (int i = 0; i < nx; ++i)
        for (int j = 0; j < ny; ++j) {
            ItemRandom r(seed, uint64_t(i) * uint64_t(ny) + uint64_t(j));
            const Vec3f offset(float(i) * step, float(j) * step, 0.0f);
            const Affine xf = Affine::translate(offset + box.center()) * Affine::rotate({0, 0, 1}, 360.0f * r.next()) *
                              Affine::translate(-box.center());
            b.append(object, xf);
        }
    b.count("instances", uint64_t(nx) * uint64_t(ny));
    return b.finish();
}

Scene make_room(const Params& p, const std::function<Scene(const std::string&)>& load_spec) {
    const Scene object = load_spec(p.get("object"));
    const float size = float(p.get_float("size"));
    // A closed box of side `size` object-diameters, the object standing in the middle.
    const Bounds3f box = object.bounds();
    const float side = size * std::max(box.diagonal(), 1e-6f);
    const Vec3f lo = box.center() - Vec3f(0.5f * side), hi = lo + Vec3f(side);
    SceneBuilder b("room");
    b.append(object, Affine());
    b.begin_group("room");
    const Vec3f c[8] = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z},
                        {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z}, {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
    const int faces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};
    for (const auto& f : faces) b.add_quad(c[f[0]], c[f[1]], c[f[2]], c[f[3]]);
    b.end_group();
    Scene s = b.finish();
    s.camera = CameraSpec{lo + (hi - lo) * 0.15f, box.center(), {0, 0, 1}, 60.0f};
    s.lights.push_back({lo + (hi - lo) * Vec3f(0.5f, 0.5f, 0.9f)});
    return s;
}

}  // namespace rb
