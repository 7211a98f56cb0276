tasc_test(NAME vlm DEPS tasc::vlm)
