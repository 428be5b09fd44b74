# The harness library (workloads, runs, verification, output) and the raybench program.
add_library(rb_harness STATIC
  trace.cpp
  workloads.cpp
  ray_file.cpp
  runner.cpp
  results.cpp
  environment.cpp
  verify.cpp
  render.cpp
  image.cpp
)
target_include_directories(rb_harness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated
                                      PRIVATE ${RB_STB_INCLUDE_DIR})
target_link_libraries(rb_harness PUBLIC rb_accel rb_scenes nlohmann_json::nlohmann_json TBB::tbb
                                 PRIVATE OpenMeshCore stb)

add_executable(raybench main.cpp)
target_link_libraries(raybench PRIVATE rb_harness CLI11::CLI11)
