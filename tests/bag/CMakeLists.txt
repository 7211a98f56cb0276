# Bag reader tests: rosbag2's own bags (../shared/fixtures/rosbag2, skipped when absent), bags
# written by Foxglove's MCAP + CDR writers (node, tests/bag/node; skipped unless installed),
# corruption and the end-to-end export of one of our closed-loop trials.
tasc_test(NAME bag DEPS tasc::bag tasc::scene tasc::trace tasc::robot tasc::synth tasc::sim)
if(TARGET test_bag)
  add_dependencies(test_bag tasc)
endif()
