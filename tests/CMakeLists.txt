# One executable per test file; its folder (unit, physics, regression, mpi) is its ctest label.
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(granflow_test_main OBJECT gtest_main.cpp)
target_link_libraries(granflow_test_main PUBLIC GTest::gtest granflow::kokkos)

set(GRANFLOW_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(GRANFLOW_CASES ${CMAKE_SOURCE_DIR}/cases)

foreach(label unit physics regression)
  file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${label}/test_*.cpp)
  if(GRANFLOW_EXCLUDE_REGEX)
    list(FILTER _tests EXCLUDE REGEX "${GRANFLOW_EXCLUDE_REGEX}")
  endif()
  foreach(src IN LISTS _tests)
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src} $<TARGET_OBJECTS:granflow_test_main>)
    target_link_libraries(${name} PRIVATE granflow_scenes GTest::gtest granflow_warnings ${HDF5_C_LIBRARIES})
    target_include_directories(${name} PRIVATE ${HDF5_INCLUDE_DIRS})
    target_compile_definitions(${name} PRIVATE GRANFLOW_TEST_DATA="${GRANFLOW_TEST_DATA}"
                                               GRANFLOW_CASES="${GRANFLOW_CASES}"
                                               GRANFLOW_BINARY="$<TARGET_FILE:granflow>")
    add_dependencies(${name} granflow)
    gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS ${label} TIMEOUT 900)
  endforeach()
endforeach()
