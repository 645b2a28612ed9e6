// The one clock the run's timings use (monotonic) and seconds between two of its points.
#pragma once
#include <chrono>

namespace pbrtfilm {

using Clock = std::chrono::steady_clock;

inline double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }
inline double SecondsSince(Clock::time_point a) { return Seconds(a, Clock::now()); }

}  // namespace pbrtfilm
