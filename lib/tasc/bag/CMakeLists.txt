# ROS 2 bags: sqlite3 storage (libsqlite3), MCAP with zstd/lz4 chunks (libzstd, liblz4, CRC-32
# from zlib), metadata.yaml (yaml-cpp), CDR decoding, and bag -> capture / trace export.
# All third-party headers stay inside the .cpp files.
find_package(yaml-cpp REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)
find_library(TASC_ZSTD_LIBRARY NAMES zstd REQUIRED)
find_library(TASC_LZ4_LIBRARY NAMES lz4 REQUIRED)
tasc_module(NAME bag DEPS tasc::core tasc::scene tasc::trace tasc::robot
            PRIVATE_DEPS SQLite::SQLite3 ZLIB::ZLIB ${TASC_ZSTD_LIBRARY} ${TASC_LZ4_LIBRARY} yaml-cpp
                         spdlog::spdlog)
