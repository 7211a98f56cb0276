# End-to-end tests: run the built `tasc` binary (path in $TASC_BIN) and check exit codes, stdout
# and files. They need the binary built first.
tasc_test(NAME cli DEPS tasc::core tasc::geometry)
if(TARGET test_cli)
  add_dependencies(test_cli tasc)
endif()
