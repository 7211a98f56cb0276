#pragma once
// Mathematical constants, defined once (C++17 has no std::numbers).

namespace tasc {

inline constexpr double kPi = 3.14159265358979323846;

}  // namespace tasc
