#pragma once
// The message kinds of fuzz_messages: the first byte of an input, modulo kKinds.

namespace scrollgrid::fuzz {

enum class Kind : unsigned char {
  kDisparity,
  kStereoPair,
  kMapDelta,
  kMapKeyframe,
  kEdtUpdate,
  kOdometry,
  kGoal,
  kTrajectory,
  kFaultControl,
};
inline constexpr int kKinds = 9;

}  // namespace scrollgrid::fuzz
