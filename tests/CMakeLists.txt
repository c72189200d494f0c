find_package(GTest REQUIRED)

set(FVR_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the shared real volumes")

function(fvr_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE fvr_core GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/tests ${CMAKE_SOURCE_DIR}/tools)
  target_compile_definitions(${name} PRIVATE FVR_SHARED_DATA="${FVR_SHARED_DATA}"
                                             FVR_BINARY="$<TARGET_FILE_DIR:${name}>/../fvr")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

include(GoogleTest)
fvr_test(kernel_test kernel_test.cpp)
fvr_test(spectrum_test spectrum_test.cpp)
fvr_test(projection_test projection_test.cpp)
fvr_test(view_test view_test.cpp)
fvr_test(raysum_test raysum_test.cpp)

if(FVR_BUILD_IO)
  fvr_test(io_test io_test.cpp)
  target_link_libraries(io_test PRIVATE fvr_io)
  fvr_test(real_volume_test real_volume_test.cpp)
  target_link_libraries(real_volume_test PRIVATE fvr_io)
  fvr_test(cli_test cli_test.cpp)
  target_link_libraries(cli_test PRIVATE fvr_io)
  add_dependencies(cli_test fvr)
endif()
