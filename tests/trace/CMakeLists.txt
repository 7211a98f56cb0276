tasc_test(NAME trace DEPS tasc::trace)
