#pragma once
// What the report says about where it ran: the CPU (lscpu's model name), the cores, the
// threads mograd used, the date (UTC) and the commit the binary was built from ("unknown"
// when it was built outside a git checkout).
#include <string>

namespace mograd::report {

struct Machine {
  std::string cpu, date_utc, commit;
  unsigned cores = 0;
  int threads = 0;
};

Machine describe_machine();

// "0.1.0, commit abc1234": what `mograd --version` prints.
std::string build_version();

}  // namespace mograd::report
