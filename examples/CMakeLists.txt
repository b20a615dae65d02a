# One program per capability; each is plain C++ run on the host backend, or on CUDA with
# --backend cuda in a CUDA build (compiled then by nvcc from a generated .cu).
function(disc_example name source)
  if(DISC_ENABLE_CUDA)
    set(cu ${CMAKE_CURRENT_BINARY_DIR}/${name}.cu)
    file(CONFIGURE OUTPUT ${cu} CONTENT "#include \"${CMAKE_CURRENT_SOURCE_DIR}/${source}\"\n")
    add_executable(${name} ${cu})
    target_link_libraries(${name} PRIVATE disc::disc_cuda)
  else()
    add_executable(${name} ${source})
  endif()
  target_link_libraries(${name} PRIVATE disc::disc disc_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endfunction()

disc_example(disc_voxelize voxelize_cloud/main.cpp)
target_link_libraries(disc_voxelize PRIVATE disc::stb)
disc_example(disc_dbscan dbscan_cloud/main.cpp)
disc_example(disc_demo demo/main.cpp)
