# libFuzzer targets (clang, -DGRAN_FUZZ=ON with GRAN_SANITIZE=ON): one per
# parser of untrusted input. scripts/fuzz builds and runs them on the seed
# corpora of corpus/<target>/.
foreach(target json_body state series request)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE gran_http gran_warnings)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
