#include "bvh.h"

#include <immintrin.h>

namespace rb {

namespace {

/// Enough for any tree build_bvh makes: SAH splits stop at depth 48 and count halving below
/// that adds at most 32 more levels.
constexpr uint32_t kStackSize = 128;

/// A child to visit: a Node index (count 0) or a leaf's primitive range.
struct Pending {
    uint32_t first, count;
    float entry;
};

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
    const uint32_t n = scene_->num_primitives();
    std::vector<Bounds3f> boxes(n);
    ScopedCharge box_charge(ctx.budget, boxes.size() * sizeof(Bounds3f), "BVH primitive boxes");
    for (uint32_t p = 0; p < n; ++p) boxes[p] = scene_->prim_bounds(p);
    const BvhTree tree = build_bvh(boxes, config_, ctx.budget);

    ctx.budget.charge(std::max<size_t>(1, n) * sizeof(Node) + n * sizeof(uint32_t), "BVH nodes");
    flatten(tree);
    order_ = tree.order;

    copied_verts_ = !scene_->has_motion();
    verts_.clear();
    if (copied_verts_) {
        ctx.budget.charge(order_.size() * sizeof(TriangleVerts), "BVH triangle copy");
        verts_.resize(order_.size());
        for (size_t i = 0; i < order_.size(); ++i)
            if (const uint32_t p = order_[i]; p < scene_->num_triangles())
                scene_->triangle_at(p, 0.0f, verts_[i].p0, verts_[i].p1, verts_[i].p2);
    }
}

void Bvh::flatten(const BvhTree& tree) {
    auto set_child = [this](uint32_t node, int c, const Bounds3f& b, uint32_t first, uint32_t count) {
        for (int a = 0; a < 3; ++a) {
            nodes_[node].planes[a][0][c] = b.lo[a];
            nodes_[node].planes[a][1][c] = b.hi[a];
        }
        nodes_[node].first[c] = first;
        nodes_[node].count[c] = count;
    };
    // Depth-first, so that a node's nearer subtree tends to sit next to it in memory.
    struct Emitted {
        uint32_t first, count, depth;
    };
    auto emit = [&](auto&& self, uint32_t t, uint32_t depth) -> Emitted {
        const BvhNode& bn = tree.nodes[t];
        if (bn.is_leaf()) return {bn.index, bn.count, depth};
        const auto k = uint32_t(nodes_.size());
        nodes_.emplace_back();
        const Emitted a = self(self, t + 1, depth + 1), b = self(self, bn.index, depth + 1);
        set_child(k, 0, tree.nodes[t + 1].bounds, a.first, a.count);
        set_child(k, 1, tree.nodes[bn.index].bounds, b.first, b.count);
        return {k, 0, std::max(a.depth, b.depth)};
    };

    nodes_.assign(1, Node{});
    set_child(0, 1, Bounds3f(), 0, 0);  // never hit: an empty box
    max_depth_ = 0;
    if (tree.nodes.empty()) {
        set_child(0, 0, Bounds3f(), 0, 0);
        return;
    }
    const Emitted root = emit(emit, 0, 0);
    set_child(0, 0, tree.nodes[0].bounds, root.first, root.count);
    max_depth_ = root.depth;
}

size_t Bvh::memory_bytes() const {
    return nodes_.size() * sizeof(Node) + order_.size() * sizeof(uint32_t) + verts_.size() * sizeof(TriangleVerts);
}

StructureStats Bvh::structure_stats() const {
    // The binary tree's nodes are the children stored in the Nodes (the root is nodes_[0]'s
    // child 0); SAH cost as in Meister et al. 2021, eq. 1, with this BVH's own constants.
    double inner_area = 0, leaf_cost = 0, leaves = 0, nodes = 0;
    for (const Node& node : nodes_)
        for (int c = 0; c < 2; ++c) {
            if (&node == &nodes_[0] && c == 1) continue;
            const Bounds3f b = node.bounds(c);
            if (b.empty()) continue;
            ++nodes;
            if (node.count[c]) {
                ++leaves;
                leaf_cost += double(b.area()) * node.count[c];
            } else {
                inner_area += double(b.area());
            }
        }
    const double root_area = nodes_[0].bounds(0).area();
    const double sah = root_area > 0 ? (config_.cost_traversal * inner_area + config_.cost_intersect * leaf_cost) / root_area : 0;
    return {{"nodes", nodes},
            {"leaves", leaves},
            {"max_depth", double(max_depth_)},
            {"sah_cost", sah},
            {"prims_per_leaf", leaves > 0 ? double(order_.size()) / leaves : 0.0}};
}

std::string Bvh::validate() const {
    if (!scene_) return "not built";
    std::vector<uint32_t> seen(scene_->num_primitives(), 0);
    // (child reference, parent box, depth)
    struct Item {
        uint32_t node;
        int child;
        Bounds3f parent;
        uint32_t depth;
    };
    const float inf = kInfinity;
    std::vector<Item> stack{{0, 0, Bounds3f(Vec3f(-inf), Vec3f(inf)), 0}};
    while (!stack.empty()) {
        const Item it = stack.back();
        stack.pop_back();
        const Node& node = nodes_[it.node];
        const int c = it.child;
        const Bounds3f box = node.bounds(c);
        if (it.depth >= kStackSize) return "deeper than the traversal stack";
        if (!it.parent.contains(box)) return "a child box pokes out of its parent's";
        if (node.count[c]) {
            if (size_t(node.first[c]) + node.count[c] > order_.size()) return "leaf range out of bounds";
            for (uint32_t i = node.first[c]; i < node.first[c] + node.count[c]; ++i) {
                const uint32_t p = order_[i];
                if (p >= seen.size()) return "primitive id out of range";
                ++seen[p];
                if (!box.contains(scene_->prim_bounds(p)))
                    return "primitive " + std::to_string(p) + " pokes out of its leaf";
            }
        } else if (!box.empty()) {
            const uint32_t k = node.first[c];
            if (k == 0 || k >= nodes_.size()) return "interior child index out of range";
            for (int cc = 0; cc < 2; ++cc) stack.push_back({k, cc, box, it.depth + 1});
            for (int cc = 0; cc < 2; ++cc)
                if (nodes_[k].bounds(cc).empty()) return "empty child below an interior node";
        }
    }
    for (size_t p = 0; p < seen.size(); ++p)
        if (seen[p] != 1) return "primitive " + std::to_string(p) + " is referenced " + std::to_string(seen[p]) + " times";
    return "";
}

namespace {

/// The per-ray constants of the two-box test, the SIMD form of slab_distances
/// (core/intersect.h), which it must match number for number: a node's lo0 lo1 hi0 hi1 planes of
/// an axis are permuted so that the near planes (the high ones for a negative direction) come
/// first, then t = (plane - org) * inv gives near distances in lanes 0-1 and far ones in 2-3.
struct BoxTester {
#ifdef __AVX__
    __m256 org_xy, inv_xy;
    __m256i perm_xy;
    __m128 org_z, inv_z;
    __m128i perm_z;
#else
    __m128 org[3], inv[3];
    bool negative[3];
#endif
    __m128 tmin, robust;

    explicit BoxTester(const PreparedRay& r) {
        const int near_first[2][4] = {{0, 1, 2, 3}, {2, 3, 0, 1}};
#ifdef __AVX__
        const int* px = near_first[r.negative[0]];
        const int* py = near_first[r.negative[1]];
        const int* pz = near_first[r.negative[2]];
        org_xy = _mm256_setr_ps(r.org.x, r.org.x, r.org.x, r.org.x, r.org.y, r.org.y, r.org.y, r.org.y);
        inv_xy = _mm256_setr_ps(r.inv_dir.x, r.inv_dir.x, r.inv_dir.x, r.inv_dir.x, r.inv_dir.y, r.inv_dir.y,
                                r.inv_dir.y, r.inv_dir.y);
        perm_xy = _mm256_setr_epi32(px[0], px[1], px[2], px[3], py[0], py[1], py[2], py[3]);
        org_z = _mm_set1_ps(r.org.z);
        inv_z = _mm_set1_ps(r.inv_dir.z);
        perm_z = _mm_setr_epi32(pz[0], pz[1], pz[2], pz[3]);
#else
        for (int a = 0; a < 3; ++a) {
            org[a] = _mm_set1_ps(r.org[a]);
            inv[a] = _mm_set1_ps(r.inv_dir[a]);
            negative[a] = r.negative[a];
        }
#endif
        tmin = _mm_set1_ps(r.tmin);
        robust = _mm_set1_ps(kRobustFarScale);
    }

    /// Tests both children of `node` against [tmin, cull]: returns the hit mask (bit c for
    /// child c) and the entry distances. With `ZeroDir` (a direction component is zero, so
    /// 0 * inf can make a lane NaN) the reductions keep the accumulator as the second operand of
    /// min/max, which then ignores the NaN; otherwise they may pair lanes freely.
    template <bool ZeroDir>
    int test(const Bvh::Node& node, float cull, float& e0, float& e1) const {
#ifdef __AVX__
        const __m256 xy = _mm256_permutevar_ps(_mm256_load_ps(&node.planes[0][0][0]), perm_xy);
        const __m128 z = _mm_permutevar_ps(_mm_load_ps(&node.planes[2][0][0]), perm_z);
        const __m256 txy = _mm256_mul_ps(_mm256_sub_ps(xy, org_xy), inv_xy);
        const __m128 tx = _mm256_castps256_ps128(txy), ty = _mm256_extractf128_ps(txy, 1);
        const __m128 tz = _mm_mul_ps(_mm_sub_ps(z, org_z), inv_z);
#else
        __m128 t3[3];
        for (int a = 0; a < 3; ++a) {
            __m128 p = _mm_load_ps(&node.planes[a][0][0]);
            if (negative[a]) p = _mm_shuffle_ps(p, p, _MM_SHUFFLE(1, 0, 3, 2));
            t3[a] = _mm_mul_ps(_mm_sub_ps(p, org[a]), inv[a]);
        }
        const __m128 tx = t3[0], ty = t3[1], tz = t3[2];
#endif
        __m128 near, far;
        if constexpr (ZeroDir) {
            near = _mm_max_ps(tz, _mm_max_ps(ty, _mm_max_ps(tx, tmin)));
            far = _mm_min_ps(tz, _mm_min_ps(ty, tx));
        } else {
            near = _mm_max_ps(_mm_max_ps(tx, ty), _mm_max_ps(tz, tmin));
            far = _mm_min_ps(_mm_min_ps(tx, ty), tz);
        }
        far = _mm_min_ps(_mm_mul_ps(far, robust), _mm_set1_ps(cull));
        e0 = _mm_cvtss_f32(near);
        e1 = _mm_cvtss_f32(_mm_movehdup_ps(near));
        return _mm_movemask_ps(_mm_cmple_ps(near, _mm_movehl_ps(far, far))) & 3;
    }
};

}  // namespace

void Bvh::prefetch_child(const Node& node, int c) const {
    const void* p = node.count[c] == 0 ? static_cast<const void*>(nodes_.data() + node.first[c])
                    : copied_verts_     ? static_cast<const void*>(verts_.data() + node.first[c])
                                        : static_cast<const void*>(order_.data() + node.first[c]);
    _mm_prefetch(static_cast<const char*>(p), _MM_HINT_T0);
}

template <bool AnyHit, bool ZeroDir, class S>
void Bvh::traverse(const PreparedRay& r, Hit& hit, bool& found, S& stats) const {
    const BoxTester boxes(r);
    // Box distances carry a few ulps of rounding, so boxes are culled against the best distance
    // widened by the same factor as the far planes: a primitive exactly at the best distance
    // (which may still win the tie on primitive id) or exactly at the ray's tmax is never lost.
    float tmax = AnyHit ? r.tmax : hit.t;
    float cull = tmax * kRobustFarScale;

    Pending stack[kStackSize];
    uint32_t size = 0;
    Pending current{0, 0, r.tmin};
    for (;;) {
        if (current.count == 0) {
            const Node& node = nodes_[current.first];
            RB_COUNT(stats, node_visits, current.first != 0);
            // Start fetching both children while this node's boxes are tested: the next node's
            // address is known only after the test, and waiting for its line from L2 or L3
            // would otherwise sit on the critical path of every step.
            prefetch_child(node, 0);
            prefetch_child(node, 1);
            float e0, e1;
            const int mask = boxes.test<ZeroDir>(node, cull, e0, e1);
            if (mask == 3) {
                // Both hit: visit the nearer first, push the other with its entry distance.
                if (e1 < e0) {
                    stack[size++] = {node.first[0], node.count[0], e0};
                    current = {node.first[1], node.count[1], e1};
                } else {
                    stack[size++] = {node.first[1], node.count[1], e1};
                    current = {node.first[0], node.count[0], e0};
                }
                continue;
            }
            if (mask == 1) {
                current = {node.first[0], node.count[0], e0};
                continue;
            }
            if (mask == 2) {
                current = {node.first[1], node.count[1], e1};
                continue;
            }
        } else {
            RB_COUNT(stats, node_visits, 1);
            RB_COUNT(stats, leaf_visits, 1);
            RB_COUNT(stats, prim_tests, current.count);
            for (uint32_t i = current.first; i < current.first + current.count; ++i) {
                const uint32_t prim = order_[i];
                float t, u, v;
                const bool h = copied_verts_ && prim < scene_->num_triangles()
                                   ? intersect_triangle(r, verts_[i].p0, verts_[i].p1, verts_[i].p2, tmax, t, u, v)
                                   : scene_->intersect(prim, r, tmax, t, u, v);
                if (!h) continue;
                found = true;
                if constexpr (AnyHit) return;
                if (closer(t, prim, hit)) {
                    hit = {t, u, v, prim};
                    tmax = t;
                    cull = t * kRobustFarScale;
                }
            }
        }
        // Pop the next subtree that may still hold a hit no farther than the best so far (an
        // equal distance may still win the tie on primitive id).
        for (;;) {
            if (size == 0) return;
            current = stack[--size];
            if (current.entry <= cull) break;
        }
    }
}

template <bool AnyHit, class S>
bool Bvh::dispatch(const PreparedRay& ray, Hit& hit, S& stats) const {
    bool found = false;
    if (ray.dir.x == 0.0f || ray.dir.y == 0.0f || ray.dir.z == 0.0f)
        traverse<AnyHit, true>(ray, hit, found, stats);
    else
        traverse<AnyHit, false>(ray, hit, found, stats);
    return found;
}

template <class S>
void Bvh::closest(const PreparedRay& ray, Hit& hit, S& stats) const {
    dispatch<false>(ray, hit, stats);
}

template <class S>
bool Bvh::any(const PreparedRay& ray, S& stats) const {
    Hit unused;
    return dispatch<true>(ray, unused, stats);
}

template class BatchTraversal<Bvh>;

}  // namespace rb
