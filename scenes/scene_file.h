// raybench scene files (.yaml; JSON is valid YAML): a camera, materials, lights and a tree of
// objects (meshes from files, generated scenes, spheres, triangles, quads, polygons) with
// transforms and per-object linear motion. The format is described in scenes/README.md and by
// the JSON Schema scenes/scene.schema.json. Errors name the file, the line and the key path.
#pragma once

#include <functional>
#include <string>

#include "core/scene.h"

namespace rb {

bool is_scene_file(const std::string& spec);

/// Loads a scene file; `load_spec` makes the scenes that "scene:" entries name (generator
/// specs or other files), so that scene files compose with everything the registry knows.
Scene load_scene_file(const std::string& path, const std::function<Scene(const std::string&)>& load_spec);

}  // namespace rb
