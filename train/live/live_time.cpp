#include "train/live/live_time.h"

#include <cmath>

#include <fmt/format.h>

namespace mograd {

double LiveFrameTime::seconds(double day) const {
  // CsvClock: seconds_of_day + FF.fff / rate, FF.fff parsed from three decimals; an integer
  // count of milliframes over 1000.0 is that same double.
  const double frame = static_cast<double>(milliframes) / 1000.0;
  return day + static_cast<double>(seconds_of_day) + frame / rate;
}

LiveFrameTime live_frame_time(const LiveLinkPacket& p) {
  LiveFrameTime t;
  // decode_live_link has checked 1 <= rate <= 1000.
  const std::int64_t num = p.rate_numerator, den = p.rate_denominator;
  t.rate = static_cast<int>((num + den - 1) / den);
  const std::int64_t per_second = std::int64_t{t.rate} * 1000;
  const std::int64_t total = std::int64_t{p.frame_number} * 1000 + std::llround(p.subframe * 1000.0);
  t.seconds_of_day = total / per_second;
  t.milliframes = total % per_second;
  return t;
}

void set_live_frame_time(LiveLinkPacket& p, std::int64_t seconds_of_day, double frame, int rate) {
  const double whole = std::floor(frame);
  p.frame_number = static_cast<std::int32_t>(seconds_of_day * rate + static_cast<std::int64_t>(whole));
  p.subframe = static_cast<float>(frame - whole);
  if (p.subframe >= 1.0f) p.subframe = std::nextafter(1.0f, 0.0f);
  p.rate_numerator = rate;
  p.rate_denominator = 1;
}

void append_timecode(std::string& out, const LiveFrameTime& t) {
  const std::int64_t s = t.seconds_of_day;
  fmt::format_to(std::back_inserter(out), "{:02}:{:02}:{:02}:{:02}.{:03}", (s / 3600) % 24, (s / 60) % 60, s % 60,
                 t.milliframes / 1000, t.milliframes % 1000);
}

}  // namespace mograd
