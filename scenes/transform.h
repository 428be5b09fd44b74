// Affine transforms of scene geometry (row-major 3x4: a linear part and a translation).
#pragma once

#include <cmath>
#include <numbers>

#include "core/vec.h"

namespace rb {

struct Affine {
    float m[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};

    Vec3f point(const Vec3f& p) const {
        return {m[0][0] * p.x + m[0][1] * p.y + m[0][2] * p.z + m[0][3],
                m[1][0] * p.x + m[1][1] * p.y + m[1][2] * p.z + m[1][3],
                m[2][0] * p.x + m[2][1] * p.y + m[2][2] * p.z + m[2][3]};
    }
    Vec3f vector(const Vec3f& v) const {
        return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
                m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
    }
    /// This transform applied after `inner`.
    Affine operator*(const Affine& inner) const {
        Affine r;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 4; ++j) {
                float v = j == 3 ? m[i][3] : 0.0f;
                for (int k = 0; k < 3; ++k) v += m[i][k] * inner.m[k][j];
                r.m[i][j] = v;
            }
        return r;
    }
    /// The common scale factor when the linear part is a rotation times a uniform scale, else
    /// a negative number (spheres cannot take such a transform).
    float uniform_scale() const {
        const Vec3f c0(m[0][0], m[1][0], m[2][0]), c1(m[0][1], m[1][1], m[2][1]), c2(m[0][2], m[1][2], m[2][2]);
        const float s = length(c0);
        const float tol = 1e-5f * std::max(s, 1e-30f);
        const bool uniform = std::fabs(length(c1) - s) <= tol && std::fabs(length(c2) - s) <= tol &&
                             std::fabs(dot(c0, c1)) <= tol * s && std::fabs(dot(c0, c2)) <= tol * s &&
                             std::fabs(dot(c1, c2)) <= tol * s;
        return uniform ? s : -1.0f;
    }

    static Affine translate(const Vec3f& t) {
        Affine a;
        a.m[0][3] = t.x, a.m[1][3] = t.y, a.m[2][3] = t.z;
        return a;
    }
    static Affine scale(const Vec3f& s) {
        Affine a;
        a.m[0][0] = s.x, a.m[1][1] = s.y, a.m[2][2] = s.z;
        return a;
    }
    /// Rotation by `degrees` about `axis` (right-handed).
    static Affine rotate(Vec3f axis, float degrees) {
        axis = normalize(axis);
        const float r = degrees * std::numbers::pi_v<float> / 180.0f, c = std::cos(r), s = std::sin(r), t = 1 - c;
        Affine a;
        const float x = axis.x, y = axis.y, z = axis.z;
        a.m[0][0] = t * x * x + c, a.m[0][1] = t * x * y - s * z, a.m[0][2] = t * x * z + s * y;
        a.m[1][0] = t * x * y + s * z, a.m[1][1] = t * y * y + c, a.m[1][2] = t * y * z - s * x;
        a.m[2][0] = t * x * z - s * y, a.m[2][1] = t * y * z + s * x, a.m[2][2] = t * z * z + c;
        return a;
    }
};

}  // namespace rb
