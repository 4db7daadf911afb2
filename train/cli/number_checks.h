#pragma once
// The checks of numeric options, in place of CLI11's PositiveNumber, NonNegativeNumber and
// Range: they refuse NaN and infinities (CLI11's accept NaN: every comparison with it is
// false) and say what was expected as a person writes it ("expected a number > 0, got
// 'nan'"), not as the double's range ("0.000000 to 1797693134862315708…" with 309 digits).
// A value that is not a number at all is named as such ("--threads: expected an integer in
// [1, 1024], got 'abc'").
#include <CLI/CLI.hpp>

namespace mograd {

CLI::Validator positive_number();      // finite, > 0
CLI::Validator non_negative_number();  // finite, >= 0
CLI::Validator number_in(double lo, double hi);               // finite, in [lo, hi]
CLI::Validator integer_in(long long lo, long long hi);         // a whole number in [lo, hi]
// For 64-bit counts and seeds, whose upper bound (1e18) is no one's concern: "an integer >= 1".
CLI::Validator positive_integer();
CLI::Validator non_negative_integer();

}  // namespace mograd
