# SPDX-License-Identifier: BSD-3-Clause
# libFuzzer targets (clang only): configure with
#   CC=clang CXX=clang++ cmake -S . -B build/fuzz -G Ninja -DGRANFLOW_ENABLE_FUZZ=ON
# which builds the whole tree with -fsanitize=address,undefined and the targets with
# -fsanitize=fuzzer. Seed corpora: tests/fuzz/corpus_case, tests/fuzz/corpus_gmsh.
foreach(t fuzz_case fuzz_gmsh)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE granflow_scenes)
  target_compile_options(${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
endforeach()
