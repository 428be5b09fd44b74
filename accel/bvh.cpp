#include "bvh.h"

#include <chrono>

namespace rb {

namespace {

/// Enough for any tree build_bvh makes: SAH splits stop at depth 48 and count halving below
/// that adds at most 32 more levels.
constexpr uint32_t kStackSize = 128;

}  // namespace

ParamSchema Bvh::schema() {
    return {
        {"split", ParamType::Choice, "binned-sah",
         "split strategy: binned SAH (Wald 2007) or full-sweep SAH (MacDonald-Booth 1990)",
         {"binned-sah", "sah"}},
        {"leaf", ParamType::Int, "4", "largest leaf; larger nodes are always split", {}, 1, 255},
        {"bins", ParamType::Int, "16", "bins per axis of the binned builder", {}, 2, 256},
        {"ct", ParamType::Float, "1", "SAH cost of a traversal step", {}, 1e-6, 1e6},
        {"ci", ParamType::Float, "1", "SAH cost of a primitive test", {}, 1e-6, 1e6},
    };
}

Bvh::Bvh(const Params& params) {
    config_.split = params.get("split") == "sah" ? BvhSplit::SweepSah : BvhSplit::BinnedSah;
    config_.max_leaf = uint32_t(params.get_int("leaf"));
    config_.bins = uint32_t(params.get_int("bins"));
    config_.cost_traversal = float(params.get_float("ct"));
    config_.cost_intersect = float(params.get_float("ci"));
}

void Bvh::build(const BuildContext& ctx) {
    scene_ = &ctx.scene;
    config_.threads = ctx.threads;
    std::vector<Bounds3f> boxes(scene_->num_primitives());
    ScopedCharge box_charge(ctx.budget, boxes.size() * sizeof(Bounds3f), "BVH primitive boxes");
    for (uint32_t p = 0; p < boxes.size(); ++p) boxes[p] = scene_->prim_bounds(p);
    tree_ = build_bvh(boxes, config_, ctx.budget);

    copied_verts_ = !scene_->has_motion();
    verts_.clear();
    if (copied_verts_) {
        ctx.budget.charge(tree_.order.size() * sizeof(TriangleVerts), "BVH triangle copy");
        verts_.resize(tree_.order.size());
        for (size_t i = 0; i < tree_.order.size(); ++i)
            if (const uint32_t p = tree_.order[i]; p < scene_->num_triangles())
                scene_->triangle_at(p, 0.0f, verts_[i].p0, verts_[i].p1, verts_[i].p2);
    }

    max_depth_ = 0;
    if (!tree_.nodes.empty()) {
        std::vector<std::pair<uint32_t, uint32_t>> stack{{0u, 0u}};
        while (!stack.empty()) {
            auto [index, depth] = stack.back();
            stack.pop_back();
            max_depth_ = std::max(max_depth_, depth);
            if (!tree_.nodes[index].is_leaf()) {
                stack.push_back({index + 1, depth + 1});
                stack.push_back({tree_.nodes[index].index, depth + 1});
            }
        }
    }
}

size_t Bvh::memory_bytes() const {
    return tree_.nodes.size() * sizeof(BvhNode) + tree_.order.size() * sizeof(uint32_t) +
           verts_.size() * sizeof(TriangleVerts);
}

StructureStats Bvh::structure_stats() const {
    size_t leaves = 0;
    for (const BvhNode& n : tree_.nodes) leaves += n.is_leaf();
    return {{"nodes", double(tree_.nodes.size())},
            {"leaves", double(leaves)},
            {"max_depth", double(max_depth_)},
            {"sah_cost", sah_cost(tree_, config_.cost_traversal, config_.cost_intersect)},
            {"prims_per_leaf", leaves ? double(tree_.order.size()) / double(leaves) : 0.0}};
}

std::string Bvh::validate() const {
    std::vector<Bounds3f> boxes(scene_ ? scene_->num_primitives() : 0);
    for (uint32_t p = 0; p < boxes.size(); ++p) boxes[p] = scene_->prim_bounds(p);
    std::string why = validate_bvh(tree_, boxes);
    if (why.empty() && max_depth_ >= kStackSize) why = "tree deeper than the traversal stack";
    return why;
}

template <bool AnyHit, class S>
bool Bvh::traverse(const PreparedRay& r, Hit& hit, S& stats) const {
    const BvhNode* nodes = tree_.nodes.data();
    if (tree_.nodes.empty()) return false;
    float tmax = AnyHit ? r.tmax : hit.t;
    float entry, exit;
    if (!intersect_box(nodes[0].bounds, r, r.tmin, tmax, entry, exit)) return false;

    struct Pending {
        uint32_t node;
        float entry;
    };
    Pending stack[kStackSize];
    uint32_t size = 0;
    uint32_t current = 0;
    bool found = false;
    for (;;) {
        const BvhNode& node = nodes[current];
        RB_COUNT(stats, node_visits, 1);
        if (node.is_leaf()) {
            RB_COUNT(stats, leaf_visits, 1);
            RB_COUNT(stats, prim_tests, node.count);
            for (uint32_t i = node.index; i < node.index + node.count; ++i) {
                const uint32_t prim = tree_.order[i];
                float t, u, v;
                const bool h = copied_verts_ && prim < scene_->num_triangles()
                                   ? intersect_triangle(r, verts_[i].p0, verts_[i].p1, verts_[i].p2,
                                                        tmax, t, u, v)
                                   : scene_->intersect(prim, r, tmax, t, u, v);
                if (!h) continue;
                if constexpr (AnyHit) return true;
                if (closer(t, prim, hit)) {
                    hit = {t, u, v, prim};
                    tmax = t;
                    found = true;
                }
            }
        } else {
            uint32_t a = current + 1, b = node.index;
            float ea, eb, xa, xb;
            const bool hit_a = intersect_box(nodes[a].bounds, r, r.tmin, tmax, ea, xa);
            const bool hit_b = intersect_box(nodes[b].bounds, r, r.tmin, tmax, eb, xb);
            if (hit_a && hit_b) {
                if (eb < ea) {
                    std::swap(a, b);
                    std::swap(ea, eb);
                }
                stack[size++] = {b, eb};
                current = a;
                continue;
            }
            if (hit_a || hit_b) {
                current = hit_a ? a : b;
                continue;
            }
        }
        // Pop the next subtree that may still hold a hit no farther than the best so far (an
        // equal distance may still win the tie on primitive id).
        for (;;) {
            if (size == 0) return found;
            const Pending next = stack[--size];
            if (next.entry <= tmax) {
                current = next.node;
                break;
            }
        }
    }
}

template <class S>
void Bvh::closest(const PreparedRay& ray, Hit& hit, S& stats) const {
    traverse<false>(ray, hit, stats);
}

template <class S>
bool Bvh::any(const PreparedRay& ray, S& stats) const {
    Hit unused;
    return traverse<true>(ray, unused, stats);
}

template class BatchTraversal<Bvh>;

}  // namespace rb
