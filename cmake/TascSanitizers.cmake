# -DTASC_SANITIZE=ON builds everything with ASan + UBSan (use a separate build directory).
if(TASC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
