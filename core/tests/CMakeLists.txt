# Unit tests (GoogleTest). Physics tests that run whole cases are in core/tests/test_*.py
# (pytest, run by `make test` with the solver built here).
find_package(GTest QUIET)
if(NOT GTest_FOUND)
  if(HYDROSPH_GTEST_SOURCE)
    add_subdirectory(${HYDROSPH_GTEST_SOURCE} ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)
    add_library(GTest::gtest_main ALIAS gtest_main)
  elseif(EXISTS /usr/src/googletest/CMakeLists.txt)
    add_subdirectory(/usr/src/googletest ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL)
    add_library(GTest::gtest_main ALIAS gtest_main)
  else()
    message(FATAL_ERROR "GoogleTest not found: install libgtest-dev or set HYDROSPH_GTEST_SOURCE")
  endif()
endif()
include(GoogleTest)

add_executable(hydrosph_unit_tests
  test_sph_kernels.cpp
  test_cell_grid.cpp
  test_solver_backends.cpp)
target_link_libraries(hydrosph_unit_tests PRIVATE hydrosph_core GTest::gtest_main)
gtest_discover_tests(hydrosph_unit_tests DISCOVERY_TIMEOUT 60)
