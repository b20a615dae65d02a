# A minimal project that uses disc the two supported ways (see tests/package/run_consumer.cmake).
cmake_minimum_required(VERSION 3.24)
project(disc_consumer LANGUAGES CXX)

if(DISC_CONSUMER_MODE STREQUAL "subdirectory")
  set(DISC_ENABLE_CUDA OFF CACHE BOOL "")
  add_subdirectory(${DISC_SOURCE_DIR} disc)
else()
  find_package(disc 0.1 CONFIG REQUIRED)
endif()

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE disc::disc)
