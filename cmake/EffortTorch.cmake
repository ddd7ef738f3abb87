# Torch-heavy targets share one precompiled header, built once by effort_torch_pch and reused by
# every other target (the LibTorch headers cost ~20 s per translation unit, and ~1 min per header
# built). Its own target, not one of the framework's areas: a target that builds a precompiled
# header lists it among its objects, which the framework's aggregates pass to the linker.
# Reuse needs the same compile options everywhere: all targets take them from effort_compile_options,
# and -Winvalid-pch reports a target that could not use it.
find_package(Torch REQUIRED)
add_library(effort_torch_pch OBJECT ${CMAKE_CURRENT_LIST_DIR}/torch_pch.cpp)
target_link_libraries(effort_torch_pch PUBLIC effort_compile_options ${TORCH_LIBRARIES})
target_precompile_headers(effort_torch_pch PRIVATE <torch/torch.h>)
function(effort_use_torch target)
  target_link_libraries(${target} PUBLIC ${TORCH_LIBRARIES})
  target_precompile_headers(${target} REUSE_FROM effort_torch_pch)
endfunction()
