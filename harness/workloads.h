// Ray workloads: deterministic ray sets made from (scene, camera, seed).
//
//   primary  pinhole camera rays through pixel centres (closest hit)
//   shadow   from each primary hit to the scene's point light (any hit)
//   diffuse  one cosine-weighted bounce from each primary hit (closest hit)
//   random   origins uniform in the scene box, directions uniform on the sphere (closest hit)
//   file:P   rays read from a CSV or binary ray file (closest hit)
//
// Secondary rays depend on the primary hits. Those are found once with the `bvh` accelerator,
// whose hits are bit-identical to brute force (the tests and every run's own check say so), and
// the ray set is cached on disk under its content hash, so every accelerator in every run traces
// exactly the same rays.
#pragma once

#include <string>
#include <vector>

#include "core/params.h"
#include "core/scene.h"
#include "trace.h"

namespace rb {

struct WorkloadInfo {
    std::string name;
    std::string summary;
    ParamSchema schema;
    Query query;
};

const std::vector<WorkloadInfo>& workload_registry();

struct RaySet {
    std::string name;    ///< e.g. "primary"
    std::string params;  ///< canonical parameters
    Query query = Query::Closest;
    std::vector<Ray> rays;
    uint64_t hash = 0;   ///< identity of the ray set: scene hash, workload, parameters, seed
};

/// Checks a workload spec without generating rays; throws InputError.
void check_workload_spec(const std::string& spec);

/// Makes (or loads from `cache_dir`, when not empty) the ray set a spec names.
RaySet make_workload(const std::string& spec, const Scene& scene, uint64_t seed,
                     const std::string& cache_dir);

}  // namespace rb
