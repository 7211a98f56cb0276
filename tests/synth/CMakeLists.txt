tasc_test(NAME synth DEPS tasc::synth)
