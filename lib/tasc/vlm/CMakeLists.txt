tasc_module(NAME vlm DEPS tasc::scene)
