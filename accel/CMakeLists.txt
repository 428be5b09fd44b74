# The accelerators. CGAL is confined to cgal_aabb.cpp: it is slow to compile and adds
# -frounding-math to what it touches.
set(RB_ACCEL_CORE_SOURCES core/scene.cpp core/params.cpp)

add_library(rb_accel STATIC
  ${RB_ACCEL_CORE_SOURCES}
  brute.cpp
  bvh.cpp bvh_build.cpp
  embree_ref.cpp
  registry.cpp
)
add_library(rb::accel ALIAS rb_accel)
target_include_directories(rb_accel PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rb_accel PUBLIC rb_options TBB::tbb PRIVATE embree rb_cgal)

add_library(rb_cgal STATIC cgal_aabb.cpp)
target_include_directories(rb_cgal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rb_cgal PUBLIC rb_options PRIVATE CGAL::CGAL)
