# rb_core: rays, scenes, shared primitive tests, parameters. rb_accel: the accelerators and their
# registry. CGAL is confined to its own translation units (rb_cgal: the AABB_tree reference and
# the bounding-volume constructions): it is slow to compile and adds -frounding-math to what it
# touches.
add_library(rb_core STATIC core/scene.cpp core/params.cpp)
target_include_directories(rb_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rb_core PUBLIC rb_options)

# The BVH's sources, also compiled into the zero-cost benchmark with the counters stripped.
set(RB_BVH_SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/bvh.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/bvh_build.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/bvh_build_hierarchy.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/bvh_build_lbvh.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/bvh_build_sbvh.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/bvh_build_incremental.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/bvh_build_embree.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/bounding_volumes.cpp
    CACHE INTERNAL "BVH sources")

add_library(rb_accel STATIC
  brute.cpp
  ${RB_BVH_SOURCES}
  bv.cpp
  embree_ref.cpp
  grid_build.cpp
  grid.cpp
  nested_grid.cpp
  macro_grid.cpp
  proximity_grid.cpp
  registry.cpp
)
rb_require(Boost libboost-dev)  # header-only: the grids' radix sort
target_link_libraries(rb_accel PUBLIC rb_core TBB::tbb PRIVATE embree rb_cgal Boost::headers)

# CGAL's oriented_bounding_box needs Eigen.
include(CGAL_Eigen3_support)
add_library(rb_cgal STATIC cgal_aabb.cpp bounding_volumes_cgal.cpp)
target_link_libraries(rb_cgal PUBLIC rb_core PRIVATE CGAL::CGAL CGAL::Eigen3_support)
# Eigen's AVX-512 code trips GCC 12's -Wmaybe-uninitialized inside the compiler's own intrinsics.
set_source_files_properties(bounding_volumes_cgal.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
