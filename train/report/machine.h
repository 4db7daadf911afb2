#pragma once
// What the report says about where it ran: the CPU (lscpu's model name), the cores, the
// threads mograd used, the date (UTC) and mograd's commit when the source tree is a git
// checkout.
#include <string>

namespace mograd::report {

struct Machine {
  std::string cpu, date_utc, commit;
  unsigned cores = 0;
  int threads = 0;
};

Machine describe_machine();

}  // namespace mograd::report
