// Scene specs: generators (`teapot-stadium:teapot_tris=20000,...`, `spd-balls:sf=4`, stress
// scenes), files (meshes .obj .ply .off .stl, NFF, raybench .yaml scene files) and the scene
// files shipped in scenes/ by name (`cornell-box`).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/params.h"
#include "core/scene.h"

namespace rb {

struct SceneGenerator {
    std::string name;
    std::string category;  ///< "built-in", "SPD" (Haines' databases) or "stress"
    std::string summary;
    ParamSchema schema;
    std::function<Scene(const Params&)> create;
};

const std::vector<SceneGenerator>& scene_generators();

/// The scene files shipped in scenes/ (by name, without extension): `--scene cornell-box`.
std::vector<std::string> scene_files();

struct LoadedScene {
    Scene scene;
    std::string name;    ///< generator name or file path, as given
    std::string params;  ///< canonical generator parameters ("" for files)
};

/// Makes or loads the scene a spec names; throws InputError for unknown names, bad parameters
/// and malformed files. Scenes get a default camera and light when they bring none.
LoadedScene load_scene(const std::string& spec);

/// Checks a spec's name and parameters without building the scene (cheap, for validating a
/// whole command line before any work starts).
void check_scene_spec(const std::string& spec);

}  // namespace rb
