// Bounding volume hierarchy: a binary tree of axis-aligned boxes over the primitives.
//
//   Builders (bvh_build.cpp): binned SAH (Wald, "On fast construction of SAH-based bounding
//   volume hierarchies", IEEE RT 2007) and full-sweep SAH (Goldsmith & Salmon 1987; MacDonald &
//   Booth, "Heuristics for ray tracing using space subdivision", 1990). They see only primitive
//   boxes and return a node array plus a primitive order, so further split strategies plug in
//   without touching traversal.
//
//   Traversal (bvh.cpp): stack-based and ordered. Each traversal node holds the boxes of both
//   children of a binary node (Aila & Laine, "Understanding the efficiency of ray traversal on
//   GPUs", HPG 2009), so one 64-byte cache line serves both box tests. The nearer child is
//   visited first and the farther one is pushed with its entry distance: it is skipped once a
//   closer hit is known but still searched while it may hold one (children overlap). Any-hit
//   queries stop at the first hit. Box tests use Ize's conservative far distance, so no leaf
//   holding a hit is ever culled by rounding.
#pragma once

#include <span>
#include <vector>

#include "core/accelerator.h"
#include "core/params.h"

namespace rb {

/// A node of a built tree, depth-first (as pbrt's LinearBVHNode): the first child of an
/// interior node follows it directly, so only the second child's index is stored.
struct BvhNode {
    Bounds3f bounds;
    uint32_t index = 0;  ///< leaf: first slot in the primitive order; interior: second child
    uint32_t count = 0;  ///< primitives in a leaf; 0 for an interior node
    bool is_leaf() const { return count != 0; }
};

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

/// Builds a hierarchy over primitive boxes, charging its memory to `budget` while it runs.
/// Deterministic: the same boxes and config give the same tree for any thread count.
BvhTree build_bvh(std::span<const Bounds3f> prim_bounds, const BvhBuildConfig& config,
                  MemoryBudget& budget);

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

    /// Structural invariants of the traversal structure: every primitive referenced exactly
    /// once, child boxes inside their parent's, primitive boxes inside their leaf's, no empty
    /// interior node, depth within the traversal stack. Returns "" or the first violation.
    std::string validate() const override;

    template <class S> void closest(const PreparedRay& ray, Hit& hit, S& stats) const;
    template <class S> bool any(const PreparedRay& ray, S& stats) const;

    /// Both children of a binary node, boxes in structure-of-arrays order. 64 bytes.
    struct alignas(64) Node {
        float planes[3][2][2];  ///< [axis][0 low, 1 high][child]: one axis is one SSE load
        uint32_t first[2];      ///< interior child: its Node index; leaf: first primitive slot
        uint32_t count[2];      ///< primitives of a leaf child; 0 for an interior child

        Bounds3f bounds(int c) const {
            return {{planes[0][0][c], planes[1][0][c], planes[2][0][c]},
                    {planes[0][1][c], planes[1][1][c], planes[2][1][c]}};
        }
    };

private:
    template <bool AnyHit, class S> bool dispatch(const PreparedRay& ray, Hit& hit, S& stats) const;
    template <bool AnyHit, bool ZeroDir, class S>
    void traverse(const PreparedRay& ray, Hit& hit, bool& found, S& stats) const;
    void flatten(const BvhTree& tree);
    void prefetch_child(const Node& node, int c) const;

    struct TriangleVerts {
        Vec3f p0, p1, p2;
    };

    BvhBuildConfig config_;
    const Scene* scene_ = nullptr;
    std::vector<Node> nodes_;  ///< nodes_[0] holds the root (child 0) and an empty child 1
    std::vector<uint32_t> order_;
    /// Vertices of static triangles copied into leaf order, so a leaf reads contiguous memory;
    /// the floats are the scene's own, so the shared test gives the oracle's exact answer.
    std::vector<TriangleVerts> verts_;
    bool copied_verts_ = false;
    uint32_t max_depth_ = 0;
};

extern template class BatchTraversal<Bvh>;

}  // namespace rb
