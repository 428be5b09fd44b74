# Scene generators and mesh loading. The teapot's patch data is compiled into the binary, so
# built-in scenes work from any directory.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/data/teapot.bpt RB_TEAPOT_BPT)
configure_file(teapot_data.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/teapot_data.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS data/teapot.bpt)

add_library(rb_scenes STATIC
  scene_registry.cpp
  teapot.cpp ${CMAKE_CURRENT_BINARY_DIR}/teapot_data.cpp
  stadium.cpp
  mesh_file.cpp
)
target_include_directories(rb_scenes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rb_scenes PUBLIC rb_core PRIVATE OpenMeshCore)
