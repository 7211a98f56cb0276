tasc_test(NAME core DEPS tasc::core)
