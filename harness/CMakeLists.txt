# rb_rays: tracing and ray generation against the Accelerator interface alone (no registry),
# shared with the zero-cost benchmark. rb_harness: workloads, runs, verification, output. And the
# raybench program.
add_library(rb_rays STATIC trace.cpp ray_generators.cpp ray_tree.cpp ray_file.cpp)
target_include_directories(rb_rays PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rb_rays PUBLIC rb_core TBB::tbb)

add_library(rb_harness STATIC
  workloads.cpp
  runner.cpp
  results.cpp
  environment.cpp
  verify.cpp
  render.cpp
  image.cpp
  scene_tools.cpp
  renderer.cpp
  suite.cpp
)
target_include_directories(rb_harness PUBLIC ${CMAKE_BINARY_DIR}/generated PRIVATE ${RB_STB_INCLUDE_DIR})
target_link_libraries(rb_harness PUBLIC rb_rays rb_accel rb_scenes nlohmann_json::nlohmann_json
                                 PRIVATE OpenMeshCore stb tomlplusplus::tomlplusplus)

add_executable(raybench main.cpp)
target_link_libraries(raybench PRIVATE rb_harness CLI11::CLI11)
