# Benchmarks: built with the project, run by hand (never by CTest).
add_executable(train_step_bench train_step_bench.cpp)
target_link_libraries(train_step_bench PRIVATE effort_framework effort_torch effort_plugins effort_torch_plugins)
effort_use_torch(train_step_bench)
target_compile_definitions(train_step_bench PRIVATE EFFORT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

add_executable(dist_step_bench dist_step_bench.cpp)
target_link_libraries(dist_step_bench PRIVATE effort_framework effort_torch effort_plugins effort_torch_plugins)
effort_use_torch(dist_step_bench)

if(EFFORT_WITH_GRPC)
  add_executable(serve_bench serve_bench.cpp)
  target_link_libraries(serve_bench PRIVATE effort_framework effort_torch effort_plugins effort_torch_plugins effort_services)
  effort_use_torch(serve_bench)
  add_executable(serve_soak serve_soak.cpp)
  target_link_libraries(serve_soak PRIVATE effort_framework effort_torch effort_plugins effort_torch_plugins effort_services)
  effort_use_torch(serve_soak)
endif()
