#include "teapot.h"

#include <cmath>
#include <sstream>

namespace rb {

extern const char* const kTeapotBpt;

namespace {

struct Patch {
    int du = 0, dv = 0;
    std::vector<Vec3f> points;  // (du+1) x (dv+1), row-major in u
};

std::vector<Patch> parse_bpt(const char* text) {
    std::istringstream in(text);
    int count = 0;
    in >> count;
    std::vector<Patch> patches(size_t(std::max(count, 0)));
    for (Patch& p : patches) {
        in >> p.du >> p.dv;
        p.points.resize(size_t((p.du + 1) * (p.dv + 1)));
        for (Vec3f& v : p.points) in >> v.x >> v.y >> v.z;
    }
    if (!in) throw std::logic_error("embedded teapot data is malformed");
    return patches;
}

// Bernstein polynomials of degree n at s.
std::vector<double> bernstein(int n, double s) {
    std::vector<double> b(size_t(n + 1));
    for (int i = 0; i <= n; ++i) {
        double binom = 1;
        for (int k = 1; k <= i; ++k) binom = binom * (n - k + 1) / k;
        b[size_t(i)] = binom * std::pow(s, i) * std::pow(1 - s, n - i);
    }
    return b;
}

Vec3f evaluate(const Patch& p, double s, double t) {
    const std::vector<double> bu = bernstein(p.du, s), bv = bernstein(p.dv, t);
    double x = 0, y = 0, z = 0;
    for (int i = 0; i <= p.du; ++i)
        for (int j = 0; j <= p.dv; ++j) {
            const Vec3f& c = p.points[size_t(i * (p.dv + 1) + j)];
            const double w = bu[size_t(i)] * bv[size_t(j)];
            x += w * c.x, y += w * c.y, z += w * c.z;
        }
    return {float(x), float(y), float(z)};
}

}  // namespace

uint32_t teapot_resolution(uint32_t triangles) {
    return std::max(1u, uint32_t(std::lround(std::sqrt(double(triangles) / (2.0 * 32)))));
}

void append_teapot(SceneBuilder& builder, uint32_t n, float scale, bool drop_degenerate) {
    static const std::vector<Patch> patches = parse_bpt(kTeapotBpt);
    // Newell's part order: 4 rim, 8 body, 4 handle, 4 spout, 8 lid, 4 bottom patches.
    static const std::pair<const char*, int> parts[] = {{"rim", 4},   {"body", 8}, {"handle", 4},
                                                        {"spout", 4}, {"lid", 8},  {"bottom", 4}};
    builder.begin_group("teapot");
    size_t next = 0;
    for (const auto& [part, count] : parts) {
        builder.begin_group(part);
        for (int k = 0; k < count && next < patches.size(); ++k, ++next) {
            const uint32_t base = builder.num_vertices();
            std::vector<Vec3f> grid;
            for (uint32_t i = 0; i <= n; ++i)
                for (uint32_t j = 0; j <= n; ++j) {
                    grid.push_back(evaluate(patches[next], double(i) / n, double(j) / n) * scale);
                    builder.add_vertex(grid.back());
                }
            // The SPD rule for a cusp triangle: two or more vertices on the z axis.
            auto degenerate = [&](uint32_t a, uint32_t b, uint32_t c) {
                int on_axis = 0;
                for (uint32_t k : {a, b, c})
                    on_axis += std::fabs(grid[k].x) < 1e-4f * scale && std::fabs(grid[k].y) < 1e-4f * scale;
                return drop_degenerate && on_axis >= 2;
            };
            for (uint32_t i = 0; i < n; ++i)
                for (uint32_t j = 0; j < n; ++j) {
                    const uint32_t a = i * (n + 1) + j, b = a + 1, c = a + n + 1, d = c + 1;
                    if (!degenerate(a, c, d)) builder.add_triangle(base + a, base + c, base + d);
                    if (!degenerate(a, d, b)) builder.add_triangle(base + a, base + d, base + b);
                }
        }
        builder.end_group();
    }
    builder.end_group();
}

}  // namespace rb
