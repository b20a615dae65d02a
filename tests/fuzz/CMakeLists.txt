# libFuzzer targets (clang only; -DDISC_BUILD_FUZZERS=ON, see scripts/fuzz.sh and
# docs/reliability.md): one binary disc_fuzz_<name> per input path, built with libFuzzer,
# AddressSanitizer and UndefinedBehaviorSanitizer, and
# disc_fuzz_make_corpus, which writes the hand-made seed corpora of tests/fuzz/corpus.
set(disc_fuzz_targets ply xyz npy map_file dataset inference integrate)
# Every report aborts, except that UBSan's `null` and `nonnull-attribute` checks stay recoverable
# so that tests/support/ubsan.supp can silence the two known reports it lists; UBSAN_OPTIONS sets
# halt_on_error=1, so any other report of those checks still stops the run.
set(disc_fuzz_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=all
                         -fsanitize-recover=null,nonnull-attribute
                         -fno-omit-frame-pointer)
set(disc_ubsan_options
    "UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1:suppressions=${PROJECT_SOURCE_DIR}/tests/support/ubsan.supp")
add_custom_target(disc_fuzzers)
foreach(name IN LISTS disc_fuzz_targets)
  add_executable(disc_fuzz_${name} ${name}.cpp)
  target_link_libraries(disc_fuzz_${name} PRIVATE disc::disc disc::stb)
  target_compile_options(disc_fuzz_${name} PRIVATE -fsanitize=fuzzer ${disc_fuzz_sanitizers} -g)
  target_link_options(disc_fuzz_${name} PRIVATE -fsanitize=fuzzer ${disc_fuzz_sanitizers})
  add_dependencies(disc_fuzzers disc_fuzz_${name})
  # ctest replays the committed seeds (and any regression inputs) once: a quick check that no
  # known input crashes; scripts/fuzz.sh does the fuzzing.
  add_test(NAME fuzz_${name}
           COMMAND disc_fuzz_${name} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(fuzz_${name} PROPERTIES LABELS fuzz ENVIRONMENT "${disc_ubsan_options}")
endforeach()
add_executable(disc_fuzz_make_corpus make_corpus.cpp)
target_link_libraries(disc_fuzz_make_corpus PRIVATE disc::disc disc::stb)
target_compile_options(disc_fuzz_make_corpus PRIVATE ${disc_fuzz_sanitizers} -g)
target_link_options(disc_fuzz_make_corpus PRIVATE ${disc_fuzz_sanitizers})
add_dependencies(disc_fuzzers disc_fuzz_make_corpus)
