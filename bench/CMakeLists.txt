# Benchmarks: built with the project, run by hand (never by CTest). Each appends its figures to a
# results file (bench_results.h); EFFORT_SOURCE_DIR names the checkout whose commit they record.
function(effort_bench name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE effort_framework effort_torch effort_plugins
                        effort_torch_plugins ${ARGN})
  effort_use_torch(${name})
  target_compile_definitions(${name} PRIVATE EFFORT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endfunction()

effort_bench(train_step_bench)
effort_bench(dist_step_bench)
effort_bench(effort_term_bench)
if(EFFORT_WITH_GRPC)
  effort_bench(serve_bench effort_services)
  effort_bench(serve_soak effort_services)
  effort_bench(distill_bench effort_services)
endif()
# The README's performance table from the results file (no LibTorch).
add_executable(bench_table bench_table.cpp)
target_link_libraries(bench_table PRIVATE effort_framework)
