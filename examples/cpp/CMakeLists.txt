# A lab's program using taco: cmake -S examples/cpp -B build -DCMAKE_PREFIX_PATH=PREFIX
cmake_minimum_required(VERSION 3.16)
project(taco_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(taco 0.1 CONFIG REQUIRED)
add_executable(remesh_stats main.cpp)
target_compile_options(remesh_stats PRIVATE -Wall -Wextra)
target_link_libraries(remesh_stats PRIVATE taco::taco)
