#pragma once
// Fixed seeds for every randomised test, so a failure reproduces.

#include <cstdint>
#include <random>

namespace scrollgrid::test {

inline constexpr std::uint64_t kSeed = 20261214;

inline std::mt19937_64 seededRng(std::uint64_t salt = 0) { return std::mt19937_64(kSeed + salt); }

}  // namespace scrollgrid::test
