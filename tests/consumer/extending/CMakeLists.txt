# The examples of docs/extending.md, as a user's own project builds them: against the installed
# grains (find_package), each a program that checks its own physics and exits 1 when it fails.
cmake_minimum_required(VERSION 3.21)
project(grains_extending LANGUAGES CXX)
find_package(grains REQUIRED)
enable_testing()
foreach(example contact_part couple_part contact_law field long_range rotation_scheme)
  add_executable(${example} ${example}.cpp)
  target_link_libraries(${example} PRIVATE grains::grains)
  target_compile_options(${example} PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Werror>)
  add_test(NAME ${example} COMMAND ${example})
endforeach()
