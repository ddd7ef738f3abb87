# Torch-heavy targets share one precompiled header, built once by effort_torch_pch and reused by
# every other target (the LibTorch headers cost ~20 s per translation unit, and ~1 min per header
# built). Its own target, not one of the framework's areas: a target that builds a precompiled
# header lists it among its objects, which the framework's aggregates pass to the linker.
# Reuse needs the same compile options everywhere: all targets take them from effort_compile_options,
# and -Winvalid-pch reports a target that could not use it.
find_package(Torch REQUIRED)
# Its version, from its own header (Debian's TorchConfig states none).
find_file(EFFORT_TORCH_VERSION_H torch/version.h PATHS ${TORCH_INCLUDE_DIRS} NO_DEFAULT_PATH REQUIRED)
file(STRINGS ${EFFORT_TORCH_VERSION_H} torch_version_line REGEX "^ *\"[0-9.]+\"")
string(REGEX MATCH "[0-9][0-9.]*" EFFORT_TORCH_VERSION "${torch_version_line}")
add_library(effort_torch_pch OBJECT ${CMAKE_CURRENT_LIST_DIR}/torch_pch.cpp)
target_link_libraries(effort_torch_pch PUBLIC effort_compile_options ${TORCH_LIBRARIES})
target_precompile_headers(effort_torch_pch PRIVATE <torch/torch.h>)
function(effort_use_torch target)
  target_link_libraries(${target} PUBLIC ${TORCH_LIBRARIES})
  target_precompile_headers(${target} REUSE_FROM effort_torch_pch)
endfunction()
