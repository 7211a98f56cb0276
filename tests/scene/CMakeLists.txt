tasc_test(NAME scene DEPS tasc::scene)
