// Top-down SAH builders for the BVH: binned (Wald 2007) and full sweep (MacDonald & Booth 1990).
//
// A node's primitives are partitioned in place in one index array, so every leaf owns a
// contiguous range of it. Subtrees above a size threshold are built as parallel tasks; nodes are
// numbered afterwards by a depth-first walk, so the result does not depend on the thread count.
#include <algorithm>
#include <atomic>
#include <numeric>

#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include "bvh.h"

namespace rb {

namespace {

/// Below this depth the SAH decides; past it nodes are halved by count, which bounds the depth
/// (and so the traversal stack) even for inputs where SAH keeps peeling off single primitives.
constexpr uint32_t kSahDepthLimit = 48;
constexpr uint32_t kParallelThreshold = 4096;

struct BuildNode {
    Bounds3f bounds;
    uint32_t begin = 0, end = 0;
    uint32_t left = 0, right = 0;  ///< children; both 0 for a leaf
};

struct Split {
    int axis = -1;
    float cost = kInfinity;
    uint32_t bin = 0;  ///< binned: last bin on the left; sweep: size of the left side
};

class Builder {
public:
    Builder(std::span<const Bounds3f> boxes, const BvhBuildConfig& config)
        : boxes_(boxes), config_(config), centroids_(boxes.size()), ids_(boxes.size()),
          nodes_(std::max<size_t>(1, 2 * boxes.size() - 1)) {
        for (size_t i = 0; i < boxes.size(); ++i) centroids_[i] = boxes[i].center();
        std::iota(ids_.begin(), ids_.end(), 0u);
    }

    BvhTree run() {
        nodes_[0].begin = 0;
        nodes_[0].end = uint32_t(ids_.size());
        next_node_ = 1;
        tbb::task_arena arena(std::max(1, config_.threads));
        arena.execute([&] {
            tbb::task_group group;
            build(0, 0, group);
            group.wait();
        });
        BvhTree tree;
        tree.nodes.reserve(next_node_);
        flatten(0, tree);
        tree.order = std::move(ids_);
        return tree;
    }

private:
    void build(uint32_t index, uint32_t depth, tbb::task_group& group) {
        BuildNode& node = nodes_[index];
        Bounds3f centroid_bounds;
        for (uint32_t i = node.begin; i < node.end; ++i) {
            node.bounds.extend(boxes_[ids_[i]]);
            centroid_bounds.extend(centroids_[ids_[i]]);
        }
        const uint32_t n = node.end - node.begin;
        if (n <= 1) return;

        uint32_t mid = node.begin;  // the split; node.begin while none is chosen
        if (depth < kSahDepthLimit) {
            const Split split = config_.split == BvhSplit::BinnedSah
                                    ? find_binned(node, Binning(centroid_bounds, config_.bins))
                                    : find_sweep(node);
            const float leaf_cost = config_.cost_intersect * float(n);
            if (n <= config_.max_leaf && (split.axis < 0 || leaf_cost <= split.cost)) return;
            if (split.axis >= 0) mid = partition(node, Binning(centroid_bounds, config_.bins), split);
        }
        if (mid == node.begin) {
            if (n <= config_.max_leaf) return;
            mid = halve(node, centroid_bounds);
        }

        const uint32_t left = next_node_.fetch_add(2);
        node.left = left;
        node.right = left + 1;
        nodes_[left].begin = node.begin;
        nodes_[left].end = mid;
        nodes_[left + 1].begin = mid;
        nodes_[left + 1].end = node.end;
        if (n >= kParallelThreshold && config_.threads > 1) {
            group.run([this, left, depth, &group] { build(left, depth + 1, group); });
            build(left + 1, depth + 1, group);
        } else {
            build(left, depth + 1, group);
            build(left + 1, depth + 1, group);
        }
    }

    float split_cost(float left_area, uint32_t nl, float right_area, uint32_t nr,
                     float parent_area) const {
        return config_.cost_traversal +
               config_.cost_intersect * (left_area * float(nl) + right_area * float(nr)) / parent_area;
    }

    // One function decides the bin of a centroid, for binning and for partitioning alike, so
    // that a centroid on a bin boundary is never counted on one side and moved to the other.
    struct Binning {
        Vec3f lo, scale;
        uint32_t bins;
        Binning(const Bounds3f& cb, uint32_t k) : lo(cb.lo), bins(k) {
            const Vec3f e = cb.hi - cb.lo;
            for (int a = 0; a < 3; ++a) {
                const float sc = float(k) / e[a];
                scale[a] = e[a] > 0.0f && std::isfinite(sc) ? sc : 0.0f;
            }
        }
        bool splittable(int axis) const { return scale[axis] > 0.0f; }
        uint32_t bin(const Vec3f& c, int axis) const {
            const int b = int((c[axis] - lo[axis]) * scale[axis]);
            return uint32_t(std::clamp(b, 0, int(bins) - 1));
        }
    };

    Split find_binned(const BuildNode& node, const Binning& binning) const {
        const uint32_t k = config_.bins;
        std::vector<Bounds3f> bin_bounds(3 * k);
        std::vector<uint32_t> bin_count(3 * k, 0);
        for (uint32_t i = node.begin; i < node.end; ++i) {
            const uint32_t p = ids_[i];
            for (int axis = 0; axis < 3; ++axis) {
                if (!binning.splittable(axis)) continue;
                const uint32_t b = axis * k + binning.bin(centroids_[p], axis);
                bin_bounds[b].extend(boxes_[p]);
                ++bin_count[b];
            }
        }
        Split best;
        const float parent_area = node.bounds.area();
        std::vector<float> right_area(k);
        std::vector<uint32_t> right_count(k);
        for (int axis = 0; axis < 3; ++axis) {
            if (!binning.splittable(axis)) continue;
            const Bounds3f* bb = &bin_bounds[axis * k];
            const uint32_t* bc = &bin_count[axis * k];
            Bounds3f acc;
            uint32_t count = 0;
            for (uint32_t b = k - 1; b > 0; --b) {
                acc.extend(bb[b]);
                count += bc[b];
                right_area[b] = acc.area();
                right_count[b] = count;
            }
            acc = Bounds3f();
            count = 0;
            for (uint32_t b = 0; b + 1 < k; ++b) {
                acc.extend(bb[b]);
                count += bc[b];
                const uint32_t nr = right_count[b + 1];
                if (count == 0 || nr == 0) continue;
                const float cost = split_cost(acc.area(), count, right_area[b + 1], nr, parent_area);
                if (cost < best.cost) best = {axis, cost, b};
            }
        }
        return best;
    }

    // Sorts the node's primitives by centroid on `axis` (ties by id, for determinism).
    void sort_range(const BuildNode& node, int axis, std::vector<uint32_t>& ids) const {
        std::sort(ids.begin() + node.begin, ids.begin() + node.end, [&](uint32_t a, uint32_t b) {
            const float ca = centroids_[a][axis], cb = centroids_[b][axis];
            return ca < cb || (ca == cb && a < b);
        });
    }

    Split find_sweep(const BuildNode& node) {
        Split best;
        const uint32_t n = node.end - node.begin;
        const float parent_area = node.bounds.area();
        std::vector<float> right_area(n);
        for (int axis = 0; axis < 3; ++axis) {
            sort_range(node, axis, ids_);
            Bounds3f acc;
            for (uint32_t i = n - 1; i > 0; --i) {
                acc.extend(boxes_[ids_[node.begin + i]]);
                right_area[i] = acc.area();
            }
            acc = Bounds3f();
            for (uint32_t i = 0; i + 1 < n; ++i) {
                acc.extend(boxes_[ids_[node.begin + i]]);
                const uint32_t nl = i + 1, nr = n - nl;
                const float cost = split_cost(acc.area(), nl, right_area[i + 1], nr, parent_area);
                if (cost < best.cost) best = {axis, cost, nl};
            }
        }
        return best;
    }

    // Moves the left side of the split to the front of the range; returns the boundary.
    uint32_t partition(const BuildNode& node, const Binning& binning, const Split& split) {
        auto first = ids_.begin() + node.begin, last = ids_.begin() + node.end;
        if (config_.split == BvhSplit::SweepSah) {
            sort_range(node, split.axis, ids_);
            return node.begin + split.bin;
        }
        auto mid = std::partition(first, last, [&](uint32_t p) {
            return binning.bin(centroids_[p], split.axis) <= split.bin;
        });
        return uint32_t(mid - ids_.begin());
    }

    // Halves the range by count along the widest centroid axis (the fallback when SAH finds
    // no split, e.g. all centroids coincide, or past the depth limit).
    uint32_t halve(const BuildNode& node, const Bounds3f& cb) {
        const int axis = max_axis(cb.extent());
        const uint32_t mid = node.begin + (node.end - node.begin) / 2;
        std::nth_element(ids_.begin() + node.begin, ids_.begin() + mid, ids_.begin() + node.end,
                         [&](uint32_t a, uint32_t b) {
                             const float ca = centroids_[a][axis], cb2 = centroids_[b][axis];
                             return ca < cb2 || (ca == cb2 && a < b);
                         });
        return mid;
    }

    uint32_t flatten(uint32_t index, BvhTree& tree) const {
        const BuildNode& node = nodes_[index];
        const uint32_t out = uint32_t(tree.nodes.size());
        tree.nodes.push_back({node.bounds, node.begin, node.end - node.begin});
        if (node.left != 0) {
            tree.nodes[out].count = 0;
            flatten(node.left, tree);
            const uint32_t second = flatten(node.right, tree);
            tree.nodes[out].index = second;
        }
        return out;
    }

    std::span<const Bounds3f> boxes_;
    BvhBuildConfig config_;
    std::vector<Vec3f> centroids_;
    std::vector<uint32_t> ids_;
    std::vector<BuildNode> nodes_;
    std::atomic<uint32_t> next_node_{1};
};

}  // namespace

BvhTree build_bvh(std::span<const Bounds3f> prim_bounds, const BvhBuildConfig& config,
                  MemoryBudget& budget) {
    const size_t n = prim_bounds.size();
    if (n == 0) return {};
    const size_t max_nodes = 2 * n - 1;
    ScopedCharge scratch(budget,
                         n * (sizeof(Vec3f) + sizeof(uint32_t)) + max_nodes * (sizeof(BuildNode) + sizeof(BvhNode)),
                         "BVH build");
    return Builder(prim_bounds, config).run();
}

}  // namespace rb
