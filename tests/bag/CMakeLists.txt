# Bag reader tests: rosbag2's own bags (../shared/fixtures/rosbag2, skipped when absent), bags
# written by Foxglove's MCAP + CDR writers (node, tests/bag/write_bag.mjs; skipped unless the npm
# packages are installed), corrupted bags (sqlite3 edits them) and the end-to-end export of one of
# our closed-loop trials.
find_package(SQLite3 REQUIRED)
tasc_test(NAME bag DEPS tasc::bag tasc::scene tasc::trace SQLite::SQLite3)
if(TARGET test_bag)
  add_dependencies(test_bag tasc)
  # test_compressed_images.cpp checks the CompressedImage decoding against OpenCV's imgcodecs.
  target_link_libraries(test_bag PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
endif()
