// `raybench render`: the primary rays of a scene shaded by surface normal, and optionally a
// heatmap of the traversal work per pixel with a colour bar.
#pragma once

#include <string>

namespace rb {

struct RenderOptions {
    std::string scene = "teapot-stadium", accel = "bvh", out = "render.png";
    int width = 512, height = 512, threads = 0;
    std::string heatmap;      ///< "", "nodes" or "prims"
    std::string heatmap_out;  ///< defaults to OUT with "-heatmap" before the extension
};

int render(const RenderOptions& options);

}  // namespace rb
