# -DTASC_SANITIZE=ON builds everything with ASan + UBSan (use a separate build directory).
if(TASC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Under ASan Eigen switches to its hand-made aligned allocator, while Debian's precompiled PCL
  # allocates with plain malloc: a PCL cloud freed in our code then reads outside its block.
  # glibc's and ASan's malloc are 16-byte aligned on x86_64, which is all Eigen needs without AVX.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
