// Traversal counters that cost nothing when they are not wanted.
//
// Traversal code is a template over a Stats policy. The timed pass instantiates it with NoStats,
// whose counting statements are discarded at compile time (`if constexpr`); a separate counted
// pass instantiates it with TraversalCounters. One binary therefore yields both timings and
// counts, and the timings always come from code without counters in it. Defining
// RB_STRIP_COUNTERS removes the counting statements from the source altogether; the zero-cost
// benchmark builds the BVH that way to show that the NoStats pass is just as fast.
#pragma once

#include <cstdint>
#include <type_traits>

namespace rb {

struct NoStats {
    static constexpr bool enabled = false;
};

struct TraversalCounters {
    static constexpr bool enabled = true;
    uint64_t node_visits = 0;    ///< interior and leaf nodes (or tree cells) whose box was entered
    uint64_t leaf_visits = 0;    ///< leaves / non-empty cells whose primitives were tested
    uint64_t prim_tests = 0;     ///< ray-primitive intersection tests
    uint64_t cells_visited = 0;  ///< grid cells stepped through (spatial subdivisions)
    uint64_t mailbox_skips = 0;  ///< primitive tests avoided by mailboxing
    /// Leaf visits (for per-object bounding volumes: volumes hit) whose primitive tests found no
    /// hit closer than the best so far: with leaf_visits, how tight the volumes are.
    uint64_t leaf_misses = 0;

    TraversalCounters& operator+=(const TraversalCounters& o) {
        node_visits += o.node_visits;
        leaf_visits += o.leaf_visits;
        prim_tests += o.prim_tests;
        cells_visited += o.cells_visited;
        mailbox_skips += o.mailbox_skips;
        leaf_misses += o.leaf_misses;
        return *this;
    }
    bool operator==(const TraversalCounters&) const = default;
};

}  // namespace rb

#ifdef RB_STRIP_COUNTERS
#define RB_COUNT(stats, field, n) ((void)(stats))
#else
#define RB_COUNT(stats, field, n)                                            \
    do {                                                                     \
        if constexpr (std::remove_reference_t<decltype(stats)>::enabled) \
            (stats).field += (n);                                            \
    } while (0)
#endif
