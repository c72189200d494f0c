# The examples, built inside fvr's own build or on their own against an installed fvr:
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=/where/fvr/is/installed
cmake_minimum_required(VERSION 3.25)
project(fvr_examples LANGUAGES CXX)
if(NOT TARGET fvr::core)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  find_package(fvr 0.1 REQUIRED)
endif()

# The core alone: spectrum and views, checked against closed-form projections.
add_executable(check_accuracy check_accuracy.cpp)
target_link_libraries(check_accuracy PRIVATE fvr::core)

# Core and IO: load a volume, build its spectrum once, write a few views.
add_executable(render_views render_views.cpp)
target_link_libraries(render_views PRIVATE fvr::io)

# The distributed spectrum, where fvr was built with MPI: run under mpiexec.
if(TARGET fvr::mpi)
  add_executable(distributed_views distributed_views.cpp)
  target_link_libraries(distributed_views PRIVATE fvr::mpi)
endif()
