#include "scene_registry.h"

#include "core/random.h"
#include "mesh_file.h"
#include "stadium.h"
#include "teapot.h"

namespace rb {

namespace {

// Extent of the teapot's control points (Newell's data): x in [-3, 3.525], y in [-2, 2].
constexpr float kTeapotDiameter = 6.525f;

Scene make_teapot(const Params& p) {
    SceneBuilder builder("teapot");
    append_teapot(builder, teapot_resolution(uint32_t(p.get_int("tris"))), 1.0f);
    Scene s = builder.finish();
    s.camera = CameraSpec{{-7.5f, -10.5f, 6.0f}, {0.2f, 0.0f, 1.4f}, {0, 0, 1}, 40.0f};
    s.lights.push_back({{10.0f, -14.0f, 20.0f}});
    return s;
}

Scene make_teapot_stadium(const Params& p) {
    SceneBuilder builder("teapot-stadium");
    append_teapot(builder, teapot_resolution(uint32_t(p.get_int("teapot_tris"))), 1.0f);
    const float radius = float(p.get_float("ratio")) * kTeapotDiameter * 0.5f;
    append_stadium(builder, uint32_t(p.get_int("stadium_tris")), radius);
    Scene s = builder.finish();
    // Close to the teapot, looking slightly down, with the stands rising behind it.
    s.camera = CameraSpec{{-8.0f, -11.0f, 4.5f}, {0.3f, 0.0f, 1.5f}, {0, 0, 1}, 45.0f};
    s.lights.push_back({{0.25f * radius, -0.35f * radius, 0.6f * radius}});
    return s;
}

// Uniform random small triangles (and optionally spheres) in the unit cube; with motion > 0
// every primitive also moves by up to that distance between time 0 and time 1.
Scene make_random(const Params& p) {
    const auto n = uint64_t(p.get_int("n")), spheres = uint64_t(p.get_int("spheres"));
    const float size = float(p.get_float("size")), motion = float(p.get_float("motion"));
    const uint64_t seed = uint64_t(p.get_int("seed"));
    SceneBuilder builder("random");
    auto offset = [&](ItemRandom& rng) {
        return Vec3f(rng.next() - 0.5f, rng.next() - 0.5f, rng.next() - 0.5f);
    };
    auto moved = [&](const Vec3f& at0, const Vec3f& delta) -> std::optional<Vec3f> {
        if (motion <= 0.0f) return std::nullopt;
        return at0 + delta * motion;
    };
    builder.begin_group("triangles");
    for (uint64_t i = 0; i < n; ++i) {
        ItemRandom rng(seed, i);
        const Vec3f c(rng.next(), rng.next(), rng.next());
        const Vec3f delta = offset(rng);
        Vec3f v[3];
        uint32_t ids[3];
        for (int k = 0; k < 3; ++k) {
            v[k] = c + offset(rng) * size;
            ids[k] = builder.add_vertex(v[k], moved(v[k], delta));
        }
        builder.add_triangle(ids[0], ids[1], ids[2]);
    }
    builder.end_group();
    builder.begin_group("spheres");
    for (uint64_t i = 0; i < spheres; ++i) {
        ItemRandom rng(seed ^ 0x5eed5eed, i);
        const Vec3f c(rng.next(), rng.next(), rng.next());
        const float r = size * (0.25f + 0.5f * rng.next());
        builder.add_sphere(c, r, moved(c, offset(rng)));
    }
    builder.end_group();
    Scene s = builder.finish();
    s.camera = CameraSpec{{0.5f, -1.3f, 0.9f}, {0.5f, 0.5f, 0.45f}, {0, 0, 1}, 45.0f};
    s.lights.push_back({{0.3f, 0.2f, 2.5f}});
    return s;
}

// A camera looking at the scene's centre from a diagonal, at a distance that frames it, and a
// light above and behind the camera: for mesh files, which carry neither.
void add_defaults(Scene& s) {
    const Bounds3f& b = s.bounds();
    const Vec3f c = b.center();
    const float d = std::max(b.diagonal(), 1e-3f);
    if (!s.camera) {
        const int up = max_axis(b.extent()) == 1 ? 1 : 2;  // scans are often Y-up
        Vec3f up_dir(0.0f), view(0.6f, -1.0f, 0.45f);
        up_dir[up] = 1.0f;
        if (up == 1) view = {0.6f, 0.45f, 1.0f};
        s.camera = CameraSpec{c + normalize(view) * (1.2f * d), c, up_dir, 45.0f};
    }
    if (s.lights.empty()) {
        Vec3f offset = s.camera->eye - c;
        offset[s.camera->up.y != 0 ? 1 : 2] += d;
        s.lights.push_back({c + offset});
    }
}

}  // namespace

const std::vector<SceneGenerator>& scene_generators() {
    static const std::vector<SceneGenerator> table = {
        {"teapot-stadium", "Newell's teapot at the centre of a stadium of tiered seating",
         {{"teapot_tris", ParamType::Int, "20000", "teapot triangles (approximate)", {}, 64, 1e8},
          {"stadium_tris", ParamType::Int, "200000", "stadium triangles (approximate)", {}, 10, 1e9},
          {"ratio", ParamType::Float, "500", "stadium size / teapot size", {}, 1, 1e7}},
         make_teapot_stadium},
        {"teapot", "Newell's teapot alone",
         {{"tris", ParamType::Int, "20000", "triangles (approximate)", {}, 64, 1e8}},
         make_teapot},
        {"random", "uniform random small triangles (and spheres) in the unit cube",
         {{"n", ParamType::Int, "10000", "triangles", {}, 0, 1e9},
          {"spheres", ParamType::Int, "0", "spheres", {}, 0, 1e9},
          {"size", ParamType::Float, "0.02", "primitive size", {}, 1e-9, 10},
          {"motion", ParamType::Float, "0", "largest displacement between time 0 and 1", {}, 0, 10},
          {"seed", ParamType::Int, "1", "generator seed", {}, 0, 9e18}},
         make_random},
    };
    return table;
}

namespace {

const SceneGenerator& find_generator(const Spec& spec) {
    for (const SceneGenerator& g : scene_generators())
        if (g.name == spec.name) return g;
    std::string known;
    for (const SceneGenerator& g : scene_generators()) known += " " + g.name;
    throw InputError("unknown scene '" + spec.name + "'; built-in scenes:" + known +
                     "; or give a mesh file (.obj, .ply, .off, .stl)");
}

}  // namespace

void check_scene_spec(const std::string& text) {
    if (is_mesh_path(text)) return;
    const Spec spec = parse_spec(text);
    const SceneGenerator& g = find_generator(spec);
    Params(g.schema, spec.args, "scene '" + g.name + "'");
}

LoadedScene load_scene(const std::string& text) {
    LoadedScene out;
    if (is_mesh_path(text)) {
        out.scene = load_mesh(text);
        out.name = text;
    } else {
        const Spec spec = parse_spec(text);
        const SceneGenerator& g = find_generator(spec);
        const Params params(g.schema, spec.args, "scene '" + g.name + "'");
        out.scene = g.create(params);
        out.name = g.name;
        out.params = params.canonical();
    }
    add_defaults(out.scene);
    return out;
}

}  // namespace rb
