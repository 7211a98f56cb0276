tasc_test(NAME perception DEPS tasc::perception tasc::synth)
