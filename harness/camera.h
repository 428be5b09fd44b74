// A pinhole camera generating primary rays through pixels.
#pragma once

#include <cmath>
#include <numbers>

#include "core/ray.h"
#include "core/scene.h"

namespace rb {

class PinholeCamera {
public:
    PinholeCamera(const CameraSpec& spec, int width, int height)
        : eye_(spec.eye), width_(width), height_(height) {
        forward_ = normalize(spec.look_at - spec.eye);
        right_ = normalize(cross(forward_, spec.up));
        up_ = cross(right_, forward_);
        const float half = std::tan(spec.fov_deg * std::numbers::pi_v<float> / 360.0f);
        right_ *= half * float(width) / float(height);
        up_ *= half;
    }

    /// The ray through image position (x + jx, y + jy), y growing downwards; (0.5, 0.5) is a
    /// pixel's centre.
    Ray ray(int x, int y, float jx = 0.5f, float jy = 0.5f, float time = 0.0f) const {
        const float sx = 2.0f * (float(x) + jx) / float(width_) - 1.0f;
        const float sy = 1.0f - 2.0f * (float(y) + jy) / float(height_);
        Ray r;
        r.org = eye_;
        r.dir = normalize(forward_ + right_ * sx + up_ * sy);
        r.time = time;
        return r;
    }

private:
    Vec3f eye_, forward_, right_, up_;
    int width_, height_;
};

}  // namespace rb
