tasc_test(NAME robot DEPS tasc::robot)
