cmake_minimum_required(VERSION 3.25)
project(fvr VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(FVR_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(FVR_BUILD_IO "Build the ITK-based IO layer, the command line and their tests" ON)
option(FVR_BUILD_TESTS "Build the test suite" ON)
option(FVR_INSTALL "Install the libraries, headers, fvr and the CMake package" ON)

include(GNUInstallDirs)
# fvr_core and fvr_io are shared libraries; the internal ones are static and position independent.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

add_compile_options(-Wall -Wextra)
if(FVR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3 fftw3f)
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# Library core: spectrum, kernels, slice, view. Knows nothing of files or command lines.
add_library(fvr_core SHARED
  src/core/util/fft.cpp
  src/core/util/fft_plans.cpp
  src/core/util/memory.cpp
  src/core/util/threads.cpp
  src/core/util/volume.cpp
  src/core/resample/accuracy.cpp
  src/core/resample/filter_design.cpp
  src/core/resample/kernels.cpp
  src/core/resample/transform_plan.cpp
  src/core/view/quadrature/gauss_legendre.cpp
  src/core/view/quadrature/image_transform.cpp
  src/core/view/quadrature/node_phases.cpp
  src/core/view/quadrature/quadrature_view.cpp
  src/core/view/quadrature/slice_region.cpp
  src/core/view/quadrature/slice_rule.cpp
  src/core/view/filter.cpp
  src/core/view/hartley.cpp
  src/core/view/slice.cpp
  src/core/view/pose.cpp
  src/core/view/spectrum.cpp
  src/core/view/view.cpp
  src/core/view/view_sets.cpp
  src/core/view/relion_geometry.cpp
  src/core/view/ctf.cpp
  src/core/tomography/backprojection.cpp
  src/core/tomography/preconditioner.cpp
  src/core/tomography/projector.cpp
  src/core/tomography/reconstruction.cpp
  src/core/tomography/spread.cpp
  src/core/tomography/tilt_series.cpp
  src/core/tomography/wiener.cpp
  src/core/imaging/colour.cpp
  src/core/imaging/correlate.cpp
  src/core/imaging/lighting.cpp
  src/core/imaging/percentile.cpp
  src/core/imaging/phantom.cpp
  src/core/imaging/raysum.cpp
  src/core/imaging/renderer.cpp)
target_include_directories(fvr_core PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
                                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                    PRIVATE src/core)
set_target_properties(fvr_core PROPERTIES EXPORT_NAME core VERSION ${PROJECT_VERSION}
                                          SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
add_library(fvr::core ALIAS fvr_core)
# The resampler passes fixed-size SIMD vectors between always-inlined helpers.
set_source_files_properties(src/core/view/slice.cpp src/core/view/hartley.cpp src/core/view/pose.cpp src/core/tomography/spread.cpp src/core/view/quadrature/quadrature_view.cpp PROPERTIES COMPILE_OPTIONS -Wno-psabi)
target_link_libraries(fvr_core PUBLIC Threads::Threads PRIVATE PkgConfig::FFTW3 fftw3_threads fftw3f_threads)
# The nodes' phases by glibc's vector cosine and sine (libmvec), which its headers declare
# under -ffast-math; that file holds that loop alone. Scalar where there is no libmvec.
find_library(FVR_MVEC_LIBRARY mvec)
if(FVR_MVEC_LIBRARY)
  set_source_files_properties(src/core/view/quadrature/node_phases.cpp PROPERTIES
                              COMPILE_OPTIONS "-ffast-math;-fopenmp-simd")
  target_link_libraries(fvr_core PRIVATE ${FVR_MVEC_LIBRARY})
endif()

# The spectrum distributed over MPI ranks (OpenMPI, FFTW-MPI): optional, on when both are found.
option(FVR_MPI "Build the distributed spectrum when MPI and FFTW's MPI library are found" ON)
set(FVR_HAVE_MPI OFF)
if(FVR_MPI)
  find_package(MPI COMPONENTS CXX QUIET)
  find_library(FFTW3_MPI_LIBRARY fftw3_mpi)
  find_library(FFTW3F_MPI_LIBRARY fftw3f_mpi)
  find_path(FFTW3_MPI_INCLUDE_DIR fftw3-mpi.h)
  if(MPI_CXX_FOUND AND FFTW3_MPI_LIBRARY AND FFTW3F_MPI_LIBRARY AND FFTW3_MPI_INCLUDE_DIR)
    set(FVR_HAVE_MPI ON)
    add_library(fvr_mpi SHARED src/mpi/distributed.cpp)
    target_include_directories(fvr_mpi PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                       PRIVATE src/core ${FFTW3_MPI_INCLUDE_DIR})
    target_link_libraries(fvr_mpi PUBLIC fvr_core MPI::MPI_CXX
                          PRIVATE ${FFTW3_MPI_LIBRARY} ${FFTW3F_MPI_LIBRARY} PkgConfig::FFTW3)
    # MPI's C interface only (mpi.h in C++ would otherwise pull in the removed C++ bindings)
    target_compile_definitions(fvr_mpi PUBLIC OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
    set_target_properties(fvr_mpi PROPERTIES EXPORT_NAME mpi VERSION ${PROJECT_VERSION}
                                             SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
    add_library(fvr::mpi ALIAS fvr_mpi)
    message(STATUS "Distributed spectrum: MPI ${MPI_CXX_VERSION} (${MPIEXEC_EXECUTABLE}), FFTW-MPI")
  else()
    message(STATUS "Distributed spectrum skipped: needs MPI and FFTW-MPI "
                   "(Debian: libopenmpi-dev openmpi-bin libfftw3-mpi-dev)")
  endif()
endif()

if(FVR_BUILD_IO)
  find_package(ITK 5.2 REQUIRED COMPONENTS ITKCommon ITKIOImageBase ITKIONRRD ITKIONIFTI ITKIOMeta
               ITKIOVTK ITKIOGDCM ITKIOPNG ITKIOTIFF ITKIOMRC)
  include(${ITK_USE_FILE})
  find_package(CLI11 CONFIG QUIET)

  # File IO on ITK: volumes in, images out.
  add_library(fvr_io SHARED src/io/volume_read.cpp src/io/volume_write.cpp src/io/file_safety.cpp src/io/image_output.cpp src/io/image_input.cpp src/io/png.cpp
              src/io/filter_file.cpp src/io/source.cpp src/io/sink.cpp src/io/transfer_function.cpp
              src/io/view_list.cpp src/io/star.cpp src/io/stack.cpp)
  target_include_directories(fvr_io PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
                                           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                  PRIVATE src/io)
  find_package(ZLIB REQUIRED)
  find_package(PNG REQUIRED)
  target_link_libraries(fvr_io PUBLIC fvr_core PRIVATE ${ITK_LIBRARIES} ZLIB::ZLIB PNG::PNG
                                                       nlohmann_json::nlohmann_json)
  set_target_properties(fvr_io PROPERTIES EXPORT_NAME io VERSION ${PROJECT_VERSION}
                                          SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  add_library(fvr::io ALIAS fvr_io)

  # The viewer's server: Boost.Beast (HTTP, WebSocket), the page embedded in the binary.
  find_package(Boost 1.74 REQUIRED)
  set(FVR_WEB_FILES index.html app.js style.css)
  set(web_cpp "${CMAKE_BINARY_DIR}/web_assets.cpp")
  set(web_content "// Generated from src/server/web: the viewer's page.\n#include <string_view>\nnamespace fvr::server {\n")
  foreach(f ${FVR_WEB_FILES})
    set(path "${CMAKE_SOURCE_DIR}/src/server/web/${f}")
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${path}")
    file(READ "${path}" data)
    string(MAKE_C_IDENTIFIER "${f}" id)
    string(APPEND web_content "extern const std::string_view web_${id};\nconst std::string_view web_${id} = R\"FVRWEB(${data})FVRWEB\";\n")
  endforeach()
  string(APPEND web_content "}  // namespace fvr::server\n")
  file(WRITE "${web_cpp}.new" "${web_content}")
  file(COPY_FILE "${web_cpp}.new" "${web_cpp}" ONLY_IF_DIFFERENT)
  add_library(fvr_server STATIC src/server/view_server.cpp src/server/frame_renderer.cpp
              src/server/access.cpp "${web_cpp}")
  target_include_directories(fvr_server PUBLIC src/server)
  target_link_libraries(fvr_server PUBLIC fvr_io fvr_core PRIVATE Boost::boost Threads::Threads
                        nlohmann_json::nlohmann_json)

  # The command line.
  add_executable(fvr src/cli/main.cpp src/cli/render_command.cpp src/cli/info_command.cpp
                     src/cli/progress.cpp src/cli/parse.cpp
                     src/cli/source.cpp src/cli/bench_command.cpp src/cli/filter_command.cpp
                     src/cli/find_command.cpp src/cli/json_line.cpp
                     src/cli/view_command.cpp src/cli/spectrum_flags.cpp src/cli/render_session.cpp src/cli/tomography.cpp
                     src/cli/backproject_command.cpp src/cli/reconstruct_command.cpp
                     src/cli/phantom_command.cpp src/cli/frame_writer.cpp
                     src/cli/wisdom_cache.cpp)
  target_include_directories(fvr PRIVATE src/cli)
  target_link_libraries(fvr PRIVATE fvr_server fvr_io fvr_core nlohmann_json::nlohmann_json)
  if(FVR_HAVE_MPI)
    target_sources(fvr PRIVATE src/cli/mpi_session.cpp src/cli/distributed_render.cpp)
    target_link_libraries(fvr PRIVATE fvr_mpi)
    target_compile_definitions(fvr PRIVATE FVR_HAVE_MPI=1)
  endif()

  # Input-to-frame latency of the viewer (docs/viewer.md).
  add_executable(view_latency tools/view_latency.cpp)
  target_link_libraries(view_latency PRIVATE Boost::boost Threads::Threads nlohmann_json::nlohmann_json)

  # Oblique views of real volumes against an independent reference (docs/accuracy.md).
  add_library(fvr_reference STATIC tests/truth/reference_projection.cpp)
  target_include_directories(fvr_reference PUBLIC tests/truth PRIVATE src/core)
  target_link_libraries(fvr_reference PUBLIC fvr_core PRIVATE PkgConfig::FFTW3)
  add_executable(oblique_table tools/oblique_table.cpp)
  target_link_libraries(oblique_table PRIVATE fvr_reference fvr_io fvr_core)
  target_compile_definitions(oblique_table PRIVATE
                             FVR_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")
  # The same volumes against the exact projection (docs/accuracy-exact.md)
  add_executable(exact_table tools/exact_table.cpp)
  target_include_directories(exact_table PRIVATE tests)
  target_link_libraries(exact_table PRIVATE fvr_reference fvr_io fvr_core)
  target_compile_definitions(exact_table PRIVATE
                             FVR_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")

  # The filter-performance study (docs/filters.md; scripts/plot_filters.sh draws its figures).
  add_executable(filter_report tools/filter_report.cpp)
  target_include_directories(filter_report PRIVATE tests/truth)
  target_link_libraries(filter_report PRIVATE fvr_io fvr_core)

  # The library used directly (also built on its own against an installed fvr, see .ci/run).
  add_subdirectory(examples)
endif()

# Accuracy table generator (docs/accuracy.md).
add_executable(accuracy_table tools/accuracy_table.cpp)
target_link_libraries(accuracy_table PRIVATE fvr_core)
target_include_directories(accuracy_table PRIVATE tests/truth)
target_compile_definitions(accuracy_table PRIVATE
                           FVR_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")
if(FVR_BUILD_IO)
  target_link_libraries(accuracy_table PRIVATE fvr_io)
  target_compile_definitions(accuracy_table PRIVATE FVR_HAVE_IO=1)
endif()

# The Python module (import fvr): pybind11 and numpy from the system, the interpreter Debian's
# by default (-DPython3_EXECUTABLE=... to choose another).
option(FVR_BUILD_PYTHON "Build the Python module (pybind11, numpy)" ON)
set(FVR_PYTHON_READY OFF)
if(FVR_BUILD_PYTHON AND NOT FVR_BUILD_IO)
  message(STATUS "Python module skipped: it needs FVR_BUILD_IO")
elseif(FVR_BUILD_PYTHON AND FVR_SANITIZE)
  message(STATUS "Python module skipped: a sanitized module does not load into the interpreter")
elseif(FVR_BUILD_PYTHON)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the module")
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
  if(Python3_FOUND AND Python3_NumPy_FOUND)
    find_package(pybind11 2.6 CONFIG QUIET)
  endif()
  if(NOT (Python3_FOUND AND Python3_NumPy_FOUND AND pybind11_FOUND))
    message(STATUS "Python module skipped: needs Python3 (interpreter, development files, NumPy) "
                   "and pybind11 (Debian: python3-dev python3-numpy pybind11-dev)")
  else()
    set(FVR_PYTHON_READY ON)
    pybind11_add_module(fvr_python NO_EXTRAS python/module.cpp python/views.cpp python/view_sets.cpp python/spectrum.cpp
                        python/tomography.cpp python/io.cpp python/ctf.cpp python/pose.cpp)
    target_link_libraries(fvr_python PRIVATE fvr_io fvr_core)
    set(FVR_PYTHON_BUILD_DIR "${CMAKE_BINARY_DIR}/python")
    set_target_properties(fvr_python PROPERTIES OUTPUT_NAME _fvr
                          LIBRARY_OUTPUT_DIRECTORY "${FVR_PYTHON_BUILD_DIR}/fvr")
    configure_file(python/fvr/__init__.py "${FVR_PYTHON_BUILD_DIR}/fvr/__init__.py" COPYONLY)
    configure_file(python/fvr/torch.py "${FVR_PYTHON_BUILD_DIR}/fvr/torch.py" COPYONLY)
    # Where the interpreter looks for packages under the prefix (Debian's site.py):
    # <prefix>/lib/python3/dist-packages for /usr, <prefix>/lib/python3.<minor>/dist-packages
    # otherwise (/usr/local). An empty FVR_PYTHON_INSTALL_DIR chooses it from the prefix.
    string(CONCAT fvr_python_help "Where cmake --install puts the fvr package, relative to the "
                  "prefix (empty: the interpreter's site directory for the prefix)")
    get_property(fvr_python_old_help CACHE FVR_PYTHON_INSTALL_DIR PROPERTY HELPSTRING)
    if(fvr_python_old_help STREQUAL "Where cmake --install puts the fvr package, relative to the prefix"
       AND FVR_PYTHON_INSTALL_DIR STREQUAL "${CMAKE_INSTALL_LIBDIR}/python3/dist-packages")
      # the earlier default, which no interpreter searched: choose again
      set_property(CACHE FVR_PYTHON_INSTALL_DIR PROPERTY VALUE "")
      set_property(CACHE FVR_PYTHON_INSTALL_DIR PROPERTY HELPSTRING "${fvr_python_help}")
    endif()
    set(FVR_PYTHON_INSTALL_DIR "" CACHE STRING "${fvr_python_help}")
    if(FVR_PYTHON_INSTALL_DIR)
      set(fvr_python_install_dir "${FVR_PYTHON_INSTALL_DIR}")
    elseif(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
      set(fvr_python_install_dir "lib/python3/dist-packages")
    else()
      set(fvr_python_install_dir
          "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages")
    endif()
    # The module finds the installed libfvr_* in <libdir> relative to itself.
    if(IS_ABSOLUTE "${fvr_python_install_dir}")
      file(RELATIVE_PATH fvr_python_rpath "${fvr_python_install_dir}/fvr"
           "${CMAKE_INSTALL_FULL_LIBDIR}")
    else()
      file(RELATIVE_PATH fvr_python_rpath "/${fvr_python_install_dir}/fvr"
           "/${CMAKE_INSTALL_LIBDIR}")
    endif()
    set_target_properties(fvr_python PROPERTIES INSTALL_RPATH "$ORIGIN/${fvr_python_rpath}")
    if(FVR_INSTALL)
      install(TARGETS fvr_python LIBRARY DESTINATION "${fvr_python_install_dir}/fvr")
      install(FILES python/fvr/__init__.py python/fvr/torch.py
              DESTINATION "${fvr_python_install_dir}/fvr")
    endif()
    message(STATUS "Python module: ${Python3_EXECUTABLE} (NumPy ${Python3_NumPy_VERSION}, "
                   "pybind11 ${pybind11_VERSION}), installed to <prefix>/${fvr_python_install_dir}")
  endif()
endif()

if(FVR_INSTALL)
  include(CMakePackageConfigHelpers)
  set(fvr_targets fvr_core)
  if(FVR_BUILD_IO)
    list(APPEND fvr_targets fvr_io fvr)
  endif()
  if(FVR_HAVE_MPI)
    list(APPEND fvr_targets fvr_mpi)
  endif()
  install(TARGETS ${fvr_targets} EXPORT fvrTargets
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  if(FVR_HAVE_MPI)
    install(DIRECTORY include/fvr DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  else()
    install(DIRECTORY include/fvr DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
            PATTERN mpi EXCLUDE)
  endif()
  set(fvr_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/fvr)
  install(EXPORT fvrTargets NAMESPACE fvr:: DESTINATION ${fvr_cmake_dir})
  configure_package_config_file(cmake/fvrConfig.cmake.in ${CMAKE_BINARY_DIR}/fvrConfig.cmake
                                INSTALL_DESTINATION ${fvr_cmake_dir})
  write_basic_package_version_file(${CMAKE_BINARY_DIR}/fvrConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_BINARY_DIR}/fvrConfig.cmake ${CMAKE_BINARY_DIR}/fvrConfigVersion.cmake
          DESTINATION ${fvr_cmake_dir})
endif()

if(FVR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
