tasc_test(NAME grasp DEPS tasc::grasp tasc::synth)
