#pragma once
// Polling until a condition holds, for tests of processes and transport that run asynchronously.

#include <chrono>
#include <functional>
#include <thread>

namespace scrollgrid::test {

// Calls ok() every 5 ms until it returns true or timeout_ms have passed; returns its last answer.
inline bool waitFor(const std::function<bool()>& ok, int timeout_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end) {
    if (ok()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return ok();
}

}  // namespace scrollgrid::test
