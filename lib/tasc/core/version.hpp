#pragma once
// Tool version and the git revision it was built from (written at build time).
namespace tasc {
const char* version();
const char* git_revision();
}  // namespace tasc
