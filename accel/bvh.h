// Bounding volume hierarchy: a binary tree of axis-aligned boxes over the primitives.
//
//   Builders (bvh_build.cpp): binned SAH (Wald, "On fast construction of SAH-based bounding
//   volume hierarchies", IEEE RT 2007) and full-sweep SAH (Goldsmith & Salmon 1987; MacDonald &
//   Booth, "Heuristics for ray tracing using space subdivision", 1990). They see only primitive
//   boxes and return a flat node array plus a primitive order, so further split strategies plug
//   in without touching traversal.
//
//   Traversal (bvh.cpp): stack-based and ordered. At an interior node both child boxes are
//   tested; the nearer child is visited first and the farther one is pushed with its entry
//   distance, so it is skipped once a closer hit is known but still searched while it may hold
//   one (children overlap). Any-hit queries stop at the first hit. Box tests use Ize's
//   conservative far distance, so no leaf holding a hit is ever culled by rounding.
#pragma once

#include <span>
#include <vector>

#include "core/accelerator.h"
#include "core/params.h"

namespace rb {

/// Depth-first node array layout (as pbrt's LinearBVHNode): the first child of an interior node
/// follows it directly, so only the second child's index is stored. 32 bytes.
struct BvhNode {
    Bounds3f bounds;
    uint32_t index = 0;  ///< leaf: first slot in the primitive order; interior: second child
    uint32_t count = 0;  ///< primitives in a leaf; 0 for an interior node
    bool is_leaf() const { return count != 0; }
};
static_assert(sizeof(BvhNode) == 32);

enum class BvhSplit { BinnedSah, SweepSah };

struct BvhBuildConfig {
    BvhSplit split = BvhSplit::BinnedSah;
    /// Largest leaf: a node with more primitives is always split.
    uint32_t max_leaf = 4;
    /// Bins per axis of the binned builder; more bins approach the full sweep at more cost.
    uint32_t bins = 16;
    /// SAH constants: cost of one traversal step and of one primitive test.
    float cost_traversal = 1.0f;
    float cost_intersect = 1.0f;
    int threads = 1;
};

/// A built hierarchy: nodes[0] is the root; `order` lists primitive ids, leaves own ranges of it.
struct BvhTree {
    std::vector<BvhNode> nodes;
    std::vector<uint32_t> order;
};

/// Builds a hierarchy over primitive boxes. Charges its memory (result and temporaries) to
/// `budget`. Deterministic: the same boxes and config give the same tree for any thread count.
BvhTree build_bvh(std::span<const Bounds3f> prim_bounds, const BvhBuildConfig& config,
                  MemoryBudget& budget);

/// SAH cost of a finished tree (Meister et al. 2021 eq. 1) with the given constants.
double sah_cost(const BvhTree& tree, float cost_traversal, float cost_intersect);

/// Structural invariants: every primitive referenced exactly once, children's boxes inside their
/// parent's, primitive boxes inside their leaf's, no empty interior node. Returns "" or a reason.
std::string validate_bvh(const BvhTree& tree, std::span<const Bounds3f> prim_bounds);

class Bvh final : public BatchTraversal<Bvh> {
public:
    static ParamSchema schema();
    explicit Bvh(const Params& params);

    uint32_t capabilities() const override {
        return kClosestHit | kAnyHit | kSpheres | kMotion | kCounters | kSharedTests;
    }
    void build(const BuildContext& ctx) override;
    size_t memory_bytes() const override;
    StructureStats structure_stats() const override;

    /// Checks the structural invariants of the built tree (see validate_bvh).
    std::string validate() const;

    template <class S> void closest(const PreparedRay& ray, Hit& hit, S& stats) const;
    template <class S> bool any(const PreparedRay& ray, S& stats) const;

private:
    template <bool AnyHit, class S> bool traverse(const PreparedRay& ray, Hit& hit, S& stats) const;

    struct TriangleVerts {
        Vec3f p0, p1, p2;
    };

    BvhBuildConfig config_;
    const Scene* scene_ = nullptr;
    BvhTree tree_;
    /// Vertices of static triangles copied into leaf order, so a leaf reads contiguous memory;
    /// the floats are the scene's own, so the shared test gives the oracle's exact answer.
    std::vector<TriangleVerts> verts_;
    bool copied_verts_ = false;
    uint32_t max_depth_ = 0;
};

extern template class BatchTraversal<Bvh>;

}  // namespace rb
