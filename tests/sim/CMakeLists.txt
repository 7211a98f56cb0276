tasc_test(NAME sim DEPS tasc::sim)
