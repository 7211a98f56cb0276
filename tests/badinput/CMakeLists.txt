# The bad-input corpus (docs/reliability.md): every subcommand fed malformed files and flags, each
# case checking the exit code, one stderr line naming the file or field, and no output left.
tasc_test(NAME badinput DEPS tasc::core tasc::scene)
if(TARGET test_badinput)
  add_dependencies(test_badinput tasc)
endif()
