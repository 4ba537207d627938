# SPDX-License-Identifier: BSD-3-Clause
# Benchmarks: each prints a rate and its ratio to a limit measured in the same run. A tiny mode
# of each runs in ctest (label perf) so they never rot.
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src IN LISTS _benches)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE granflow_scenes granflow_warnings)
  if(GRANFLOW_ENABLE_TESTS)
    add_test(NAME perf_${name}_tiny COMMAND ${name} --tiny)
    set_tests_properties(perf_${name}_tiny PROPERTIES LABELS perf TIMEOUT 300)
  endif()
endforeach()
